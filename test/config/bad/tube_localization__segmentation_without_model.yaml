# expect: 'segmentation_model': is required when mask_source is segmentation
depot_map: /maps/depot
mask_source: segmentation
