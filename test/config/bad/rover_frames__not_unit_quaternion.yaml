# expect: 'frames[0].quaternion_xyzw': must be a unit quaternion
frames:
  - {parent: base_link, child: cam, xyz_m: [0, 0, 1], quaternion_xyzw: [0, 0, 0, 0]}
