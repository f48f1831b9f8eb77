task: rock_sand_tube
arch: unet
classes:
- sand
- rock
- tube
input: greyscale [0, 1], 1x1xHxW
stride:
- 32
- 32
top_connected: []
edge_refinement:
  radius: 0
input_width: 612
command: train_segmentation.py --task rock_sand_tube --arch unet --width 0.1875 --crop
  256x256 --lr 1e-3 --repeat-real 4 --balance-sources --data depot_train --data /work/shared/data/ai4mars_msl_train150
  --test depot_unseen --epochs 36 --patience 10 --threads 1 --out /tmp/seg/A/rock_sand_tube.onnx
val_folders: []
seed: 1
folds: 8
fold: 0
best_epoch: 21
epochs_run: 32
prior_exponents:
  sand: 0.0
  rock: 0.5
  tube: 0.75
validation:
  all:
    accuracy: 0.8410412033980467
    iou:
      sand: 0.9119
      rock: 0.4718
      tube: 0.4694
    pixel_accuracy: 0.9181
  world:
    accuracy: 0.9298196662715177
    iou:
      sand: 0.9755
      rock: 0.7815
      tube: 0.4694
    pixel_accuracy: 0.977
  ai4mars:
    accuracy: 0.550151906638023
    iou:
      sand: 0.6938
      rock: 0.1853
      tube: 0.0
    pixel_accuracy: 0.7137
test:
  depot_unseen:
    accuracy: 0.9344947210822738
    iou:
      sand: 0.987
      rock: 0.8182
      tube: 0.4054
    pixel_accuracy: 0.9872
training_images: 874
validation_images: 69
