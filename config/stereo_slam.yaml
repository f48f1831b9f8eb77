# The stereo SLAM node (nodes/stereo_slam_node.cpp). Every value is the default of
# StereoSlamNodeConfig (stereo_slam/stereo_slam_node_config.h) and of the library's SlamOptions
# (stereo_slam/slam.h, features.h, bundle_adjustment.h, pose_graph.h).
frames:
  map: map                        # the SLAM map: the base's pose at the first pair (gravity-aligned if it stood level)
  odom: odom                      # odom -> base_link continuous, map -> odom the loop-closure correction (REP 105)
  base_link: base_link            # tf base_link -> camera is read at every pair's stamp (the mast may pan)
  camera: fetch_camera_left_optical_frame  # when a left image carries no frame_id
input: rectified                  # rectified: <side>/image_rect | raw: <side>/image_raw, rectified here from camera_info (K, D, R, P)
sync: exact                       # exact | approximate stamps of the pair and their camera_info
queue_size: 10                    # synchroniser queue
max_interval_s: 0.02              # approximate: the most the stamps of a pair may differ [s]
max_image_px: 6000000             # larger images are refused (0: no limit) [px]
deterministic: true               # true: every pair queued and processed in order; false: newest only, others dropped
publish_tf: true                  # map -> odom, odom -> base_link at each tracked pair's stamp
publish_map_tf: true              # also map -> odom (false: another localizer owns map -> odom, the SLAM is the odometry)
tf_timeout_s: 0.2                 # wait for tf base_link -> camera at a pair's stamp [s, wall time]
time_jump: reset                  # a pair older than the last one processed (bag loop): reset | drop
unsynced_warning_s: 5.0           # warn when left images arrive this long without a synchronised pair [s]
map_points_min_period_s: 1.0      # ~map_points and ~keyframes at keyframes, at most this often [s] (0: every keyframe)
path_min_period_s: 0.5            # ~path at most this often [s] (0: every pair); always after a loop closure
path_max_length: 0                # newest poses on ~path (0: the whole trajectory)
slam:
  features:
    type: akaze                   # akaze (the paper's) | orb
    akaze_threshold: 0.0001       # detector response threshold (the paper tries 1e-3 to 1e-5)
    akaze_octaves: 3
    orb_features: 1000            # per image (type orb)
    orb_levels: 4
    orb_scale_factor: 1.2
    max_features: 1000            # the strongest, spread over the grid (0: all)
    grid_cells_x: 8
    grid_cells_y: 6
  stereo:
    nndr: 0.6                     # the paper's nearest-neighbour distance ratio
    use_disparity: true           # also accept matches agreeing with the dense disparity (at keyframes)
    disparity_tolerance_px: 3.0   # the paper's "difference ratio of 3"
    row_tolerance_px: 2.0         # |v_left - v_right| at octave 0 [px]
    min_disparity_px: 0.5
    max_disparity_px: 160.0
    max_hamming: 100              # a stereo match farther than this is never accepted [bits]
  disparity:
    method: sgbm                  # sgbm | bm
    sgbm_mode: hh4                # hh4 (4 paths, full passes) | sgbm (5, single pass: biased on oblique ground) | 3way | hh
    num_disparities: 64           # multiple of 16
    block_size: 5                 # odd
    uniqueness_ratio: 10
    lr_max_diff_px: 1             # left-right consistency (< 0: off)
    speckle_window: 100
    speckle_range: 2
    scale: 1.0                    # computed at this fraction of the resolution
  keyframe_disparity: true        # dense disparity at keyframes aids the stereo matching
  keep_keyframe_images: false     # keep the left image and disparity of every keyframe (dense mapping)
  tracking:
    keyframe_ratio: 0.9           # a keyframe when tracked points < ratio x the last keyframe's
    keyframe_min_tracked: 100     # also a keyframe when fewer points are tracked (ORB-SLAM's stereo rule)
    min_keyframe_gap: 0           # frames at least between keyframes (0: the ratio alone decides)
    max_keyframe_gap: 0           # a keyframe at least every this many frames (0: never forced)
    min_tracked: 25               # fewer inliers: tracking lost
    min_init_points: 50           # stereo points needed to start the map
    search_radius_px: 15.0        # projection search about the predicted pixel
    max_hamming: 80               # tracking match threshold [bits]
    match_ratio: 0.9              # best / second best within the search window
    pnp_inlier_px: 3.0            # PnP RANSAC threshold
    pnp_iterations: 100
    min_depth_m: 0.1              # triangulated stereo points kept between these depths
    max_depth_m: 40.0
    local_keyframes: 10           # keyframes whose points form the local map
  bundle_adjustment:
    window: 10                    # newest keyframes optimised
    max_iterations: 10
    huber_px: 2.45                # robust loss scale
    outlier_px: 4.0               # observations with a larger error afterwards are removed
  loop:
    enabled: true
    vocabulary: ""                # vocabulary file, absolute ("": no loop closure, no relocalization by BoW); stereo_slam.launch sets models/stereo_slam_vocabulary_<features>.yml.gz
    min_score: 0.05               # BoW candidate score
    min_keyframe_separation: 30   # a loop candidate is at least this many keyframes older
    min_inliers: 40               # geometric verification: PnP inliers
    inlier_px: 3.0
  pose_graph:
    max_iterations: 50
    huber: 0.0                    # robust loss on edge residuals (0: none)
dense_map:                        # the dense map (dense_mapping/dense_map.h), fused at keyframes
  enabled: true
  publish_min_period_s: 2.0       # ~dense_points, ~octomap_*, ~dem, ~hillshade at keyframes, at most this often [s] (0: each)
  markers: true                   # ~octomap_markers: a cube per occupied OctoMap leaf
  confidence:                     # the keyframe's disparity (slam/disparity) filtered before it makes points
    min_ssim: 0.4                 # the paper's L_SSIM threshold on the right image warped into the left (-1: off)
    window: 7                     # SSIM window [px], odd
    left_right_check: true        # the right view's disparity must agree
    lr_max_diff_px: 1.0
    lr_full_width: true           # the right view's disparity over its whole width (images padded by num_disparities)
  cloud:
    stride: 2                     # every stride-th pixel along rows and columns makes a point
    min_depth_m: 0.3
    max_depth_m: 12.0             # farther points are left out (depth error grows with the square of depth)
  voxels:
    resolution_m: 0.05
    min_hits: 2                   # voxels seen by fewer keyframes are not in the map (the paper's filter)
    centroid: true                # a voxel is its points' mean (false: its centre)
  octomap: true                   # also an OctoMap (free space by ray casting)
  occupancy:
    resolution_m: 0.05
    max_range_m: 12.0             # rays to farther points are not cast
    discretised: true             # one ray per distinct end voxel (false: one per point, as octomap_server)
    prob_hit: 0.7
    prob_miss: 0.4
    clamp_min: 0.12
    clamp_max: 0.97
  dem:
    resolution_m: 0.3             # the paper's DEM cell [m]; ~export_dem may ask for another
    fill_max_cells: 2             # a hole is filled from measured cells within this many cells (0: never)
    sun_azimuth_deg: 315.0        # hillshade light, clockwise from north (+y)
    sun_elevation_deg: 45.0
  refuse_translation_m: 0.005     # a keyframe moved more than this (bundle adjustment, loop closure) is re-fused
  refuse_rotation_deg: 0.1
