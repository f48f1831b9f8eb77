#!/bin/bash
# The tube-localization paper's all-pairs benchmark on the world's full capture grid: renders the
# 1,040 stereo pairs once (about 10 minutes on 2 cores), localizes every ordered pair within each
# scene (539,760 pairs, about 2 hours on 2 cores), one CSV per scene, then reports from them: all
# pairs, the pairs that differ in one configuration only, and the paper's error tables (view angle
# against view angle for each other configuration). --shard k/N runs a part (on several machines);
# --merge-only reports on the CSV files of every shard copied into --out.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bin="$here/.ws/devel/lib/planetary_perception"
out="$here/.ws/bench/tube_all_pairs" grid="" jobs=$(nproc) shard="" merge_only=false
usage() {
  sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'
  echo "usage: $0 [--bin DIR (.ws/devel/lib/planetary_perception)] [--out DIR (.ws/bench/tube_all_pairs)]"
  echo "          [--grid DIR (OUT/grid)] [--jobs N (nproc)] [--shard k/N] [--merge-only]"
}
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --grid) grid=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --shard) shard=$2; shift 2 ;;
    --merge-only) merge_only=true; shift ;;
    --help|-h) usage; exit 0 ;;
    *) echo "$0: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
for tool in world_capture_grid tube_localization_eval; do
  [ -x "$bin/$tool" ] || { echo "$0: no $bin/$tool (make build first)" >&2; exit 2; }
done
[ -n "$grid" ] || grid="$out/grid"
mkdir -p "$out"
[ -f "$grid/index.yaml" ] || "$bin/world_capture_grid" --jobs "$jobs" --no-depth --out "$grid"
eval_tool() { "$bin/tube_localization_eval" --data "$grid" --jobs "$jobs" "$@"; }

# The grid's scenes (rock densities); one run per scene: its features are computed once and kept
# in memory for its pairs.
densities=$(tail -n +2 "$grid/index.csv" | cut -d, -f2 | sort -u)
suffix=${shard:+_shard${shard/\//of}}
if ! $merge_only; then
  for density in $densities; do
    csv="$out/pairs_$density$suffix.csv"
    [ -f "$csv" ] && { echo "$csv exists: kept"; continue; }
    echo "tube localization, all pairs of the $density scene${shard:+, shard $shard}:"
    eval_tool --densities "$density" ${shard:+--shard "$shard"} --csv "$csv.partial"
    mv "$csv.partial" "$csv"
  done
  [ -z "$shard" ] || { echo "shard $shard done: copy $out/pairs_*$suffix.csv of every shard into one --out, then --merge-only"; exit 0; }
fi

csvs=("$out"/pairs_*.csv)
[ -f "${csvs[0]}" ] || { echo "$0: no pairs_*.csv in $out" >&2; exit 1; }
merge=$(IFS=,; echo "${csvs[*]}")  # the eval's lists are comma-separated
report() {  # title, then the slice's options
  local title=$1; shift
  echo "$title:"
  eval_tool --merge "$merge" "$@" 2>&1 | sed -n 's/^tube_localization_eval: /  /p' || true  # (no such pairs)
}
for density in $densities; do
  report "$density, all ordered pairs" --densities "$density"
  for d in 1 2; do  # the paper's success range (60 degrees dense, 40 sparse, at 2 m)
    report "$density, $d m from the tube, pairs that differ in the view angle only" --densities "$density" \
      --distances "$d" --vary angle
  done
  for field in distance height light rig; do
    report "$density, pairs that differ in the $field only" --densities "$density" --vary "$field"
  done
done
report "the paper's error tables (rows: reference view angle, columns: query view angle)" --vary angle \
  --tables "$out/tables"
