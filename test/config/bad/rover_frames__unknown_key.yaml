# expect: unknown config key 'frames[0].rpy'
frames:
  - {parent: base_link, child: cam, xyz_m: [0, 0, 1], rpy_rad: [0, 0, 0], rpy: [0, 0, 0]}
