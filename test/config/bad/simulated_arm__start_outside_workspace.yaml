# expect: 'start_pose.xyz_m': must lie in the workspace
start_pose:
  xyz_m: [0.0, 0.0, 2.0]
