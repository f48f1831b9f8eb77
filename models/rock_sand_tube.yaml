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
  radius: 3
  eps: 0.0003
  at_working_width: true
input_width: 612
command: train_segmentation.py --task rock_sand_tube --arch unet --width 0.1875 --crop
  256x256 --lr 1e-3 --lr-schedule cosine --repeat-real 4 --balance-sources --data
  depot_train --data /work/shared/data/ai4mars_msl_train150 --test depot_unseen --epochs
  100 --patience 100 --threads 1 --out /tmp/seg/E/rock_sand_tube.onnx
val_folders: []
seed: 1
folds: 8
fold: 0
best_epoch: 85
epochs_run: 100
prior_exponents:
  sand: 0.0
  rock: 0.25
  tube: 1.0
validation:
  all:
    accuracy: 0.9267941823166567
    iou:
      sand: 0.9593
      rock: 0.7229
      tube: 0.7023
    pixel_accuracy: 0.9632
  world:
    accuracy: 0.9532102863553243
    iou:
      sand: 0.9813
      rock: 0.8281
      tube: 0.7025
    pixel_accuracy: 0.9828
  ai4mars:
    accuracy: 0.7447127376837012
    iou:
      sand: 0.8767
      rock: 0.5885
      tube: 0.0
    pixel_accuracy: 0.8952
test:
  depot_unseen:
    accuracy: 0.9529206221477985
    iou:
      sand: 0.9905
      rock: 0.8613
      tube: 0.6535
    pixel_accuracy: 0.9909
training_images: 874
validation_images: 69
