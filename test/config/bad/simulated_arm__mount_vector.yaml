# expect: 'camera_mount.xyz_m'
camera_mount:
  xyz_m: [-0.05, 0.0]
