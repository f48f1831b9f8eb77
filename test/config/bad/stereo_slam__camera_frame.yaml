# expect: 'frames.camera': must not start with '/'
frames:
  camera: /fetch_camera_left_optical_frame
