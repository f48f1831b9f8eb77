# The segmentation node with the sky / terrain model (launch/segmentation.launch
# model:=.../models/sky_terrain.onnx config:=.../config/segmentation_sky.yaml).
masks:
  - {class: sky, threshold: 0.5, min_blob_px: 200}
publish_overlay: true
overlay_alpha: 0.45
