# expect: 'queries': missing (required)
dem: /data/dem.tif
index: 0
