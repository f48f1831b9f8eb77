# expect: cycle
frames:
  - {parent: a, child: b, xyz_m: [0, 0, 1], rpy_rad: [0, 0, 0]}
  - {parent: b, child: c, xyz_m: [0, 0, 1], rpy_rad: [0, 0, 0]}
  - {parent: c, child: a, xyz_m: [0, 0, 1], rpy_rad: [0, 0, 0]}
