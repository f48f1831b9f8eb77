#!/bin/bash
# The tube-localization slices of the README: renders the world's capture grids they need (once,
# about 6 minutes on 2 cores) and runs tube_localization_eval on each slice, with the guided
# passes and light channel (the default) and with the paper's method alone (--paper). One CSV per
# run in --out.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin="$here/.ws/devel/lib/planetary_perception"
out="$here/.ws/bench" jobs=$(nproc)
usage() {
  sed -n '2,5p' "$0" | sed 's/^# \{0,1\}//'
  echo "usage: $0 [--bin DIR (.ws/devel/lib/planetary_perception)] [--out DIR (.ws/bench)] [--jobs N (nproc)]"
}
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --help|-h) usage; exit 0 ;;
    *) echo "$0: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
for tool in world_capture_grid tube_localization_eval; do
  [ -x "$bin/$tool" ] || { echo "$0: no $bin/$tool (make build first)" >&2; exit 2; }
done
grid="$out/tube_grid"
render() {  # folder, then world_capture_grid options
  local folder=$1; shift
  [ -f "$folder/index.yaml" ] || "$bin/world_capture_grid" --quiet --jobs "$jobs" --out "$folder" "$@"
}
render "${grid}_a" --densities dense --angles 60,70,80,90,100,110,120 --lights all
render "${grid}_l" --densities dense --angles 60,90,120 --distances 1 --heights 1.6 --rigs grasshopper
# The same for another scene, which the light channel's window was not chosen on.
render "${grid}_l7" --seed 7 --densities dense --angles 60,90,120 --distances 1 --heights 1.6 --rigs grasshopper
render "${grid}_w" --distances 1 --heights 1.6 --lights all --rigs grasshopper
# All pairs of view angles x lightings (65 captures, 4,160 ordered pairs), with error tables.
render "${grid}_al" --densities dense --distances 1 --heights 1.6 --rigs grasshopper
# 2 m from the tube at half and at full resolution (the paper's success range at 2 m).
render "${grid}_2m" --distances 2 --heights 1.6 --lights all --rigs grasshopper
render "${grid}_2m_full" --distances 2 --heights 1.6 --lights all --rigs grasshopper --scale 1.0
# The distance, height, rig and lighting slices again at full resolution, as the paper's images.
render "${grid}_a_full" --densities dense --angles 60,90,120 --lights all --scale 1.0 --no-depth
render "${grid}_l_full" --densities dense --angles 60,90,120 --distances 1 --heights 1.6 --rigs grasshopper \
  --scale 1.0 --no-depth
render "${grid}_l7_full" --seed 7 --densities dense --angles 60,90,120 --distances 1 --heights 1.6 \
  --rigs grasshopper --scale 1.0 --no-depth
render "${grid}_c" --densities dense --angles 60,90,120 --conditions clean,tube_half_buried,tube_buried,dusty \
  --distances 1 --heights 1.6 --lights all --rigs grasshopper

for mode in guided paper; do
  flag=()
  [ "$mode" = paper ] && flag=(--paper)
  run() {  # name, then the slice's options
    local name=$1; shift
    echo "tube localization, $mode, $name:"
    "$bin/tube_localization_eval" "${flag[@]}" --jobs "$jobs" "$@" --csv "$out/tube_${mode}_$name.csv" 2>&1 |
      grep '^tube_localization_eval' | sed 's/^tube_localization_eval: /  /'
  }
  run angles_60_120 --data "${grid}_a" --distances 1 --heights 1.6 --rigs grasshopper --vary angle
  run angles_0_180 --data "${grid}_w" --densities dense --vary angle
  run sparse_60_120 --data "${grid}_w" --densities sparse --angles 60,70,80,90,100,110,120 --vary angle
  run sparse_0_180 --data "${grid}_w" --densities sparse --vary angle
  run lights --data "${grid}_l" --vary light
  run lights_seed7 --data "${grid}_l7" --vary light
  run distances --data "${grid}_a" --angles 60,90,120 --vary distance
  run heights --data "${grid}_a" --angles 60,90,120 --vary height
  run rigs --data "${grid}_a" --angles 60,90,120 --vary rig
  run lights_full_res --data "${grid}_l_full" --vary light
  run lights_seed7_full_res --data "${grid}_l7_full" --vary light
  for v in distance height rig; do
    run "${v}s_full_res" --data "${grid}_a_full" --vary "$v"
  done
  for d in dense sparse; do
    run "${d}_2m" --data "${grid}_2m" --densities "$d" --vary angle
    run "${d}_2m_full_res" --data "${grid}_2m_full" --densities "$d" --vary angle
  done
  run angles_x_lights --data "${grid}_al" --vary distance,angle,height,light,rig --tables "$out/tube_tables_$mode"
  for c in tube_half_buried tube_buried dusty; do
    run "clean_vs_$c" --data "${grid}_c" --conditions "clean,$c" --vary angle,condition --from clean
  done
done
