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
  40 --patience 10 --threads 1 --out /tmp/rst4/rock_sand_tube.onnx
seed: 1
folds: 8
fold: 0
best_epoch: 20
epochs_run: 31
prior_exponents:
  sand: 0.0
  rock: 0.5
  tube: 1.0
validation:
  all:
    accuracy: 0.8163156153428709
    iou:
      sand: 0.8953
      rock: 0.4239
      tube: 0.4047
    pixel_accuracy: 0.9027
  world:
    accuracy: 0.8838887280636841
    iou:
      sand: 0.9706
      rock: 0.7286
      tube: 0.4047
    pixel_accuracy: 0.9725
  ai4mars:
    accuracy: 0.5566349730758319
    iou:
      sand: 0.6289
      rock: 0.2001
      tube: 0.0
    pixel_accuracy: 0.6604
test:
  depot_unseen:
    accuracy: 0.849082516923168
    iou:
      sand: 0.9802
      rock: 0.6959
      tube: 0.3312
    pixel_accuracy: 0.9807
training_images: 612
validation_images: 69
