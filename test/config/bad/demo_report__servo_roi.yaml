# expect: 'servo_goals[0].roi': must be [x, y, width, height]
groups:
  - {title: Rover, reference_frame: base_link, frames: [arm_base]}
servo_goals:
  - action: toolpoint_servo/servo_to_target
    context_camera: mast_camera
    toolpoint_camera_info: toolpoint_camera/camera_info
    ground_truth: simulated_arm/ground_truth/toolpoint_camera_pose
    roi: [10, 10, 0]
