# Fixed mounts of the Fetch rover (REP 103: base_link x forward, y left, z up; optical frames
# z forward, x right, y down). Published as static tf by the rover_frames node.
# Each entry: parent, child, xyz_m [m] and either rpy_rad (fixed axes, R = Rz Ry Rx) or
# quaternion_xyzw. arm_base -> toolpoint is not here: the arm (servo node) publishes it.
frames:
  # Stereo bar on the mast, 1.0 m up, pitched 25 deg down towards the ground ahead.
  - parent: base_link
    child: fetch_camera_link
    xyz_m: [0.40, 0.0, 1.00]
    rpy_rad: [0.0, 0.4363323129985824, 0.0]
  # Left and right optical frames, 10 cm baseline (the paper's "grasshopper" pair).
  - parent: fetch_camera_link
    child: fetch_camera_left_optical_frame
    xyz_m: [0.0, 0.05, 0.0]
    rpy_rad: [-1.5707963267948966, 0.0, -1.5707963267948966]
  - parent: fetch_camera_link
    child: fetch_camera_right_optical_frame
    xyz_m: [0.0, -0.05, 0.0]
    rpy_rad: [-1.5707963267948966, 0.0, -1.5707963267948966]
  # Context camera for choosing servo targets (the mast camera of the toolpoint paper).
  - parent: base_link
    child: mast_camera_optical_frame
    xyz_m: [0.30, 0.0, 1.80]
    rpy_rad: [-2.3561944901923448, 0.0, -1.5707963267948966]
  - parent: base_link
    child: arm_base
    xyz_m: [0.60, 0.0, 0.50]
    rpy_rad: [0.0, 0.0, 0.0]
  # The toolpoint camera looks along the tool (toolpoint x axis).
  - parent: toolpoint
    child: toolpoint_camera_optical_frame
    xyz_m: [-0.05, 0.0, 0.03]
    rpy_rad: [-1.5707963267948966, 0.0, -1.5707963267948966]
