# What `make demo` waits for and prints.
reference_frame: base_link
frames:
  - fetch_camera_link
  - fetch_camera_left_optical_frame
  - fetch_camera_right_optical_frame
  - mast_camera_optical_frame
  - arm_base
timeout_s: 10.0
