# expect: 'database': missing (required)
dem: /dems/site.tif
