# expect: 'frames[0].parent': must not start with '/'
frames:
  - {parent: /base_link, child: cam, xyz_m: [0, 0, 1], rpy_rad: [0, 0, 0]}
