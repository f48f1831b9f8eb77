# expect: 'mask_source': must be one of
depot_map: /maps/depot
mask_source: lidar
