# expect: 'max_image_px': expected an integer
depot_map: /maps/depot
mask_source: none
max_image_px: 8000x8000
