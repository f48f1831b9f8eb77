# The skyline query set that skyline_query_publisher shows as a camera. `queries` and `dem` are set
# by the launch file (default: the embedded demo set, data/demo_skyline/queries and dem.tif, made
# by `make demo`). Values here are the defaults of SkylineQueryPublisherConfig.
dem_projection: tmerc            # metric frame of a geographic DEM (as skyline_localization's)
dem_source_crs: auto             # CRS of a DEM that carries none (as skyline_localization's)
camera_height_m: 2.0             # the queries' camera above the ground (skyline_render_queries --camera-height-m)
index: 0                         # the query published
cycle: false                     # true: every query in turn, one per period, from `index` on
rate_hz: 1.0                     # images per second
camera: skyline_camera           # topics <camera>/image, camera_info, sky_mask; frames <camera>_optical_frame, <camera>_ground_truth
publish_sky_mask: true           # the query's exact sky mask on <camera>/sky_mask (false: segment the image instead)
gravity_frame: base_footprint    # parent of the optical frame: the query's pitch and roll, no yaw
dem_frame: dem                   # parent of the ground truth <camera>_ground_truth
