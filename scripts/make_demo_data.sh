#!/usr/bin/env bash
# Makes the embedded demo data in data/ from the synthetic world (deterministic: same code, same
# bytes), each part only when it is missing. Called by `make demo`.
#   usage: bash scripts/make_demo_data.sh DEVEL_LIB_DIR DATA_DIR
set -euo pipefail
bin=${1:?devel lib folder with world_capture_grid and depot_map_build}
data=${2:?data folder}
if [[ ! -f $data/demo_depot/index.yaml ]]; then
  tmp="$data/.demo_depot.tmp"
  rm -rf "$tmp"
  # A dense depot: 13 views 1 m from the tube, 1.6 m high, under all lights and the east light,
  # grasshopper rig at half resolution (1224x1024; quarter resolution finds too few rock features).
  "$bin/world_capture_grid" --out "$tmp" --densities dense --distances 1 --heights 1.6 \
    --lights all,east --rigs grasshopper --scale 0.5 --seed 1 --no-depth --quiet
  rm -rf "$data/demo_depot" "$data/demo_depot_map"
  mv "$tmp" "$data/demo_depot"
fi
if [[ ! -f $data/demo_depot_map/depot_map.yaml ]]; then
  tmp="$data/.demo_depot_map.tmp"
  rm -rf "$tmp"
  # The depot map: the 13 views under all lights (the ones depot_publisher shows as m2020_camera_<k>);
  # the Fetch pair is one of the east-light views.
  "$bin/depot_map_build" --data "$data/demo_depot" --out "$tmp" --density dense --light all \
    --rig grasshopper --distances 1 --heights 1.6 > /dev/null
  mv "$tmp" "$data/demo_depot_map"
fi
