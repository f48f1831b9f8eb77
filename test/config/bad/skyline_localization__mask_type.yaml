# expect: 'mask_type': must be one of
dem: /dems/site.tif
database: /dems/site.skydb
mask_type: probabilities
