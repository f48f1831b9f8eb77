#!/usr/bin/env bash
# Makes the embedded demo data in data/ from the synthetic world (deterministic: same code, same
# bytes). Called by `make demo` when the data is missing.
#   usage: bash scripts/make_demo_data.sh DEVEL_LIB_DIR DATA_DIR
set -euo pipefail
bin=${1:?devel lib folder with world_capture_grid}
data=${2:?data folder}
tmp="$data/.demo_depot.tmp"
rm -rf "$tmp"
# A sparse depot: 13 reference views 2 m from the tube under all lights, and Fetch views 1 m and
# 2 m away under all lights and the east light, grasshopper rig at quarter resolution (612x512).
"$bin/world_capture_grid" --out "$tmp" --densities sparse --distances 1,2 --heights 1.6 \
  --lights all,east --rigs grasshopper --scale 0.25 --seed 1 --quiet
rm -rf "$data/demo_depot"
mv "$tmp" "$data/demo_depot"
