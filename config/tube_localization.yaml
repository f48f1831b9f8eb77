# The tube localization node. `depot_map` is set by the launch file (default: the embedded demo
# depot map, data/demo_depot_map, made by `make demo`).
mask_source: segmentation        # topics | segmentation | none
rock_class: rock
rock_threshold: 0.5
sync: exact                      # exact | approximate
queue_size: 5
max_interval_s: 0.02
max_image_px: 12000000           # larger images are refused; 0: no limit
localize_every_pair: true
min_period_s: 0.0
publish_map_frames: true
publish_tf: true
map_frame: map
odom_frame: odom
base_frame: base_link
iterative: true
view_angle_weight_m_per_rad: 1.0
features:
  max_features: 4000
  contrast_threshold: 0.02
  mask_erode_px: 2
  preprocess: none               # none | clahe | local_contrast | log_highpass (see the README)
  local_sigma_px: 8.0
light_channel:                   # a second feature channel against a change of light (the README)
  enabled: true
  preprocess: log_highpass       # clahe | local_contrast | log_highpass
  local_sigma_px: 2.0
  below_inliers: 30              # tried when the plain features' motion has fewer inliers
  min_inliers: 15                # its motion kept only with this many inliers
matching:
  ratio: 0.9
  max_row_diff_px: 1.0
  min_disparity_px: 0.5
motion:
  ransac_iterations: 20000
  confidence: 0.9999
  inlier_px: 2.0
  min_matches: 6
  huber_px: 1.0
  seed: 1
  guided_radii_px: [9.0, 3.0]    # guided passes after the circular matches' motion; []: the paper's alone
  seeded_min_inliers: 10         # too few circular matches may seed them, kept with this many inliers; 0: never
