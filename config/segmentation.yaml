# The segmentation node. `model` is set by the launch file (default models/rock_sand_tube.onnx).
masks:
  - {class: rock, threshold: 0.5, min_blob_px: 50}
  - {class: tube, threshold: 0.5, min_blob_px: 20}
publish_overlay: true
overlay_alpha: 0.45
