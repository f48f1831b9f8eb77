#!/usr/bin/env bash
# Makes the embedded demo data in data/ from the synthetic world (deterministic: same code, same
# bytes), each part only when it is missing. Called by `make demo`.
#   usage: bash scripts/make_demo_data.sh DEVEL_LIB_DIR DATA_DIR
set -euo pipefail
bin=${1:?devel lib folder with world_capture_grid, depot_map_build, skyline_render_queries and world_sequence}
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
if [[ ! -f $data/demo_sequence/sequence.bag ]]; then
  tmp="$data/.demo_sequence.tmp"
  rm -rf "$tmp"
  # A short drive for stereo_slam: 60 pairs (12 s at 0.4 m/s, about 5 m of the 10 m x 7 m loop) over
  # the 40 m x 50 m site, construction rig (484x366), no mast pans; the EuRoC layout and a bag.
  "$bin/world_sequence" --out "$tmp" --bag "$tmp/sequence.bag" --rig construction --frames 60 --pan-every 0 \
    --quiet > /dev/null
  rm -rf "$data/demo_sequence"
  mv "$tmp" "$data/demo_sequence"
fi
if [[ ! -f $data/demo_skyline/queries/queries.yaml ]]; then
  tmp="$data/.demo_skyline.tmp"
  rm -rf "$tmp"
  mkdir -p "$tmp"
  # A synthetic mountain DEM, 8 km at 40 m, and 4 queries (640x320, 60 deg) off the candidate grid
  # within 600 m of its centre; seed 15: queries 0 to 2 give accepted fixes within 7 m (3 has a
  # near skyline and is rejected). skyline_localization builds database.skydb at its first start.
  "$bin/skyline_render_queries" --synthetic mountains --size-m 8000 --dem-cell-m 40 --relief-m 400 --seed 15 \
    --save-dem "$tmp/dem.tif" --out "$tmp/queries" --count 4 --width 640 --height 320 --span-m 1200 --quiet \
    > /dev/null
  rm -rf "$data/demo_skyline"
  mv "$tmp" "$data/demo_skyline"
fi
