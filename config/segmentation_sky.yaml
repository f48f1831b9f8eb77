# The segmentation node with the sky / terrain model (launch/segmentation.launch
# model:=.../models/sky_terrain.onnx config:=.../config/segmentation_sky.yaml).
masks:
  - {class: sky, threshold: 0.5, min_blob_px: 200}
# Sky only where it reaches the image's top row (the model's YAML names sky top_connected):
# over-exposed ground the network takes for sky is dropped. false for a camera rolled so far
# that the sky meets a side edge only.
top_connected: true
# The model's edge refinement (its YAML's edge_refinement: the probabilities guided-filtered by the
# image, which puts the sky's boundary on the image's edges); false: the network's coarse boundary.
edge_refinement: true
publish_overlay: true
overlay_alpha: 0.45
