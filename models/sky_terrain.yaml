task: sky_terrain
classes:
- terrain
- sky
input: greyscale [0, 1], 1x1xHxW
stride:
- 32
- 32
# Added after training (the script writes it for sky_terrain since; the scores below are the
# network's alone): sky is kept only where it reaches the image's top row (models/README.md).
top_connected:
- sky
# Added after training too (the script writes it for sky_terrain since 2026-12-18; the scores below
# stay the network's): the probabilities guided-filtered by the image (models/README.md).
edge_refinement:
  radius: 30
  eps: 0.0001
input_width: 306
command: train_segmentation.py --task sky_terrain --data /tmp/ppdata/horizons_train
  --test /tmp/ppdata/horizons_unseen --test /work/shared/data/marsscapes_137_1 --input-width
  306 --crop 288x224 --lr 1e-3 --epochs 30 --patience 8 --threads 1 --out /tmp/sky1r/sky_terrain.onnx
seed: 1
folds: 8
fold: 0
best_epoch: 28
epochs_run: 30
prior_exponents:
  terrain: 0.0
  sky: 1.0
validation:
  all:
    accuracy: 0.9807624383859952
    iou:
      terrain: 0.9599
      sky: 0.9643
    pixel_accuracy: 0.9808
  world:
    accuracy: 0.9807624383859952
    iou:
      terrain: 0.9599
      sky: 0.9643
    pixel_accuracy: 0.9808
test:
  horizons_unseen:
    accuracy: 0.9788340843648298
    iou:
      terrain: 0.9577
      sky: 0.9593
    pixel_accuracy: 0.9788
  marsscapes_137_1:
    accuracy: 0.8452468664878721
    iou:
      terrain: 0.956
      sky: 0.6842
    pixel_accuracy: 0.9599
training_images: 210
validation_images: 30
