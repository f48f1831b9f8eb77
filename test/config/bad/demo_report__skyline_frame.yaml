# expect: 'skyline_topics[0].ground_truth_frame': must not start with '/'
groups:
  - title: Rover frames
    reference_frame: base_link
    frames: [arm_base]
skyline_topics:
  - topic: skyline_localization/fix
    ground_truth_frame: /skyline_camera_ground_truth
