# expect: 'slam_topics[0].ground_truth': missing (required)
groups:
  - title: Rover frames
    reference_frame: base_link
    frames: [arm_base]
slam_topics:
  - odometry: slam_demo/stereo_slam/odometry
