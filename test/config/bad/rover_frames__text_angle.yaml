# expect: 'frames[0].rpy_rad': expected a list
frames:
  - {parent: base_link, child: cam, xyz_m: [0, 0, 1], rpy_rad: ninety}
