# expect: 'dense_map.voxels.resolution_m': must be in
dense_map:
  voxels:
    resolution_m: 0
