task: rock_sand_tube
classes:
- sand
- rock
- tube
input: greyscale [0, 1], 1x1xHxW
stride:
- 16
- 24
input_width: 612
command: train_segmentation.py --task rock_sand_tube --data /tmp/ppdata/depot_train
  --data /work/shared/data/ai4mars_msl_train150 --test /tmp/ppdata/depot_unseen --epochs
  40 --patience 10 --threads 1 --out /tmp/rst2/rock_sand_tube.onnx
seed: 1
folds: 8
fold: 0
best_epoch: 33
epochs_run: 40
prior_exponent: 0.75
validation:
  all:
    accuracy: 0.7585391403419125
    iou:
      sand: 0.9178
      rock: 0.3779
      tube: 0.3211
    pixel_accuracy: 0.9213
  world:
    accuracy: 0.8443822785597935
    iou:
      sand: 0.9541
      rock: 0.5832
      tube: 0.3211
    pixel_accuracy: 0.9562
  ai4mars:
    accuracy: 0.5106463803400106
    iou:
      sand: 0.7976
      rock: 0.0591
      tube: 0.0
    pixel_accuracy: 0.8001
test:
  depot_unseen:
    accuracy: 0.8625648377272235
    iou:
      sand: 0.9751
      rock: 0.6565
      tube: 0.2256
    pixel_accuracy: 0.9752
training_images: 612
validation_images: 69
