# What `make demo` waits for and prints.
groups:
  - title: Rover frames
    reference_frame: base_link
    frames:
      - fetch_camera_link
      - fetch_camera_left_optical_frame
      - fetch_camera_right_optical_frame
      - mast_camera_optical_frame
      - arm_base
  - title: Simulated arm (toolpoint servoing), at its start
    reference_frame: arm_base
    frames:
      - toolpoint
      - toolpoint_camera_optical_frame
      - simulated_mast_camera_optical_frame
  - title: Synthetic depot (ground truth from the world)
    reference_frame: map
    frames:
      - tube_0
      - m2020_camera_0
      - m2020_camera_6
      - m2020_camera_12
      - fetch_camera_ground_truth
camera_info_topics:
  - fetch_camera/left/camera_info
label_topics:
  - topic: fetch_camera/left/segmentation/labels
    classes: [sand, rock, tube]
timeout_s: 15.0
tube_topics:
  - topic: tube_localization/result
    ground_truth_frame: fetch_camera_ground_truth
# The skyline localization of skyline_query_publisher's query on the synthetic mountain DEM; the
# wait covers the database build at start-up.
skyline_topics:
  - topic: skyline_localization/fix
    ground_truth_frame: skyline_camera_ground_truth
    timeout_s: 120.0
# The toolpoint servo on the simulated arm: one goal, the region about a target pixel of the
# simulated mast camera's image (the toolpoint camera's footprint from 0.3 m); its errors printed
# beside the true ones from the arm's geometry.
servo_goals:
  - action: toolpoint_servo/servo_to_target
    context_camera: simulated_mast_camera
    toolpoint_camera_info: toolpoint_camera/camera_info
    ground_truth: simulated_arm/ground_truth/toolpoint_camera_pose
    target_px: [540.0, 400.0]
    timeout_s: 120.0
# Stereo SLAM on data/demo_sequence (60 pairs, 12 s of the loop over the synthetic site, replayed
# under /slam_demo): the base's odometry against the sequence's ground truth, and the dense map.
slam_topics:
  - odometry: slam_demo/stereo_slam/odometry
    ground_truth: slam_demo/ground_truth/base_pose
    dense_points: slam_demo/stereo_slam/dense_points
    node: slam_demo/stereo_slam
    timeout_s: 180.0
# Where the SLAM's map files are written (empty: not written); demo.launch sets it from its
# output_dir arg (make demo: .ws/demo_output).
output_dir: ''
