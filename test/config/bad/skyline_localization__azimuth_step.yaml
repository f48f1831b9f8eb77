# expect: 'render.azimuth_step_deg'
dem: /dems/site.tif
database: /dems/site.skydb
render: {azimuth_step_deg: 0.07}
