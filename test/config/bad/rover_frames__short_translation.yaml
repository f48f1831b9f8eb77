# expect: 'frames[0].xyz_m': must have 3 elements, got 2
frames:
  - {parent: base_link, child: cam, xyz_m: [0, 1], rpy_rad: [0, 0, 0]}
