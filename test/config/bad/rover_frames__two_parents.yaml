# expect: 'cam' already has parent 'base_link'
frames:
  - {parent: base_link, child: cam, xyz_m: [0, 0, 1], rpy_rad: [0, 0, 0]}
  - {parent: arm_base, child: cam, xyz_m: [0, 0, 1], rpy_rad: [0, 0, 0]}
