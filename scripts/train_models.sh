#!/usr/bin/env bash
# Renders the synthetic training and test sets and trains the two shipped segmentation models
# (models/rock_sand_tube.onnx, models/sky_terrain.onnx) exactly as models/README.md records.
# Deterministic given the seeds; about 100 min on 2 cores (both trainings run side by side).
#   usage: bash scripts/train_models.sh DEVEL_LIB_DIR WORK_DIR [SHARED_DATA_DIR] [MODELS_DIR]
#   (make build first; SHARED_DATA_DIR defaults to ../shared/data beside the repository)
set -euo pipefail
if [[ ${1:-} == --help || $# -lt 2 ]]; then
  sed -n '2,6p' "$0" | sed 's/^# \{0,1\}//'
  [[ ${1:-} == --help ]] && exit 0 || exit 2
fi
bin=$1
work=$2
here=$(cd "$(dirname "$0")" && pwd)
shared=${3:-$here/../../shared/data}
models=${4:-$here/../models}
for d in "$shared/ai4mars_msl_train150" "$shared/marsscapes_137_1"; do
  [[ -d $d ]] || { echo "train_models.sh: $d is missing (real training / test data)" >&2; exit 1; }
done
mkdir -p "$work" "$models"

# Depots: training scenes (seeds 11, 14-17) and unseen test scenes (seed 12), 612x512.
[[ -f $work/depot_train/index.yaml ]] || "$bin/world_capture_grid" --out "$work/depot_train" --seed 11 \
  --scale 0.25 --angles 0,40,80,120,160 --no-depth --quiet
for scene in "14 10,90,170" "15 30,110,150" "16 50,130" "17 70,180"; do
  read -r seed angles <<< "$scene"
  [[ -f $work/depot_s$seed/index.yaml ]] || "$bin/world_capture_grid" --out "$work/depot_s$seed" --seed "$seed" \
    --scale 0.25 --angles "$angles" --no-depth --quiet
done
[[ -f $work/depot_unseen/index.yaml ]] || "$bin/world_capture_grid" --out "$work/depot_unseen" --seed 12 \
  --scale 0.25 --angles 20,100,180 --lights all,west --no-depth --quiet
# Horizons: training sites (seeds 21-24) and unseen test sites (seeds 41-42).
[[ -f $work/horizons_train/index.csv ]] || "$bin/world_horizon_views" --out "$work/horizons_train" \
  --views 240 --scenes 4 --seed 21 --quiet
[[ -f $work/horizons_unseen/index.csv ]] || "$bin/world_horizon_views" --out "$work/horizons_unseen" \
  --views 60 --scenes 2 --seed 41 --quiet

train=(/usr/bin/python3 "$here/train_segmentation.py" --threads 1)
"${train[@]}" --task rock_sand_tube --arch unet --width 0.1875 --crop 256x256 --lr 1e-3 --lr-schedule cosine \
  --repeat-real 4 --balance-sources --data "$shared/ai4mars_msl_train150" --test "$work/depot_unseen" \
  --data "$work/depot_train" --data "$work/depot_s14" --data "$work/depot_s15" --data "$work/depot_s16" \
  --data "$work/depot_s17" --epochs 70 --patience 70 --out "$models/rock_sand_tube.onnx" \
  > "$work/rock_sand_tube.log" 2>&1 &
"${train[@]}" --task sky_terrain --data "$work/horizons_train" --test "$work/horizons_unseen" \
  --test "$shared/marsscapes_137_1" --input-width 306 --crop 288x224 --lr 1e-3 --epochs 30 --patience 8 \
  --out "$models/sky_terrain.onnx" > "$work/sky_terrain.log" 2>&1 &
wait
tail -n 2 "$work/rock_sand_tube.log" "$work/sky_terrain.log"
