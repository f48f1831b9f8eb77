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
  radius: 2
  eps: 0.0003
  at_working_width: true
input_width: 612
command: train_segmentation.py --task rock_sand_tube --arch unet --width 0.1875 --crop
  256x256 --lr 1e-3 --lr-schedule cosine --repeat-real 4 --balance-sources --data
  /work/shared/data/ai4mars_msl_train150 --test depot_unseen --threads 1 --data depot_train
  --data depot_s14 --data depot_s15 --data depot_s16 --data depot_s17 --epochs 70
  --patience 70 --out H/rock_sand_tube.onnx
val_folders: []
seed: 1
folds: 8
fold: 0
best_epoch: 54
epochs_run: 70
prior_exponents:
  sand: 0.0
  rock: 0.5
  tube: 1.0
validation:
  all:
    accuracy: 0.9446269685442892
    iou:
      sand: 0.9731
      rock: 0.743
      tube: 0.7999
    pixel_accuracy: 0.9751
  ai4mars:
    accuracy: 0.6670865307123365
    iou:
      sand: 0.8255
      rock: 0.4141
      tube: 0.0
    pixel_accuracy: 0.8447
  world:
    accuracy: 0.9726002646030739
    iou:
      sand: 0.9867
      rock: 0.8504
      tube: 0.7999
    pixel_accuracy: 0.9876
test:
  depot_unseen:
    accuracy: 0.9711633812525299
    iou:
      sand: 0.9923
      rock: 0.8826
      tube: 0.7693
    pixel_accuracy: 0.9927
training_images: 1574
validation_images: 169
