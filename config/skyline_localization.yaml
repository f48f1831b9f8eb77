# The skyline localization node. `dem` and `database` are set by the launch file (default: the
# embedded demo DEM and its database, data/demo_skyline/dem.tif and database.skydb, made by
# `make demo`). Values here are the defaults of SkylineLocalizationConfig.
dem_projection: tmerc            # metric frame of a geographic DEM: tmerc (about its centre) | utm
dem_source_crs: auto             # CRS of a DEM that carries none: auto | metric | any GDAL CRS (EPSG:4326)
dem_cell_m: 0.0                  # cell of the reprojected DEM [m]; 0 = the source's
build_database_if_missing: true  # build (and save) a missing database at start-up; false: stop
grid:                            # candidate positions (dem frame), when the database is built here;
  centre_x_m: 0.0                # a loaded database must have been built on the same grid
  centre_y_m: 0.0
  span_x_m: 2000.0               # 2 km x 2 km at 100 m: 21 x 21 = 441 candidates (the paper)
  span_y_m: 2000.0
  spacing_m: 100.0
render:                          # panoramas of the database (a loaded database must match them)
  azimuth_step_deg: 0.05         # must divide 360
  view_horizon_m: 5000.0         # farthest terrain that counts
  curvature: false               # lower far terrain by d^2 / (2 R)
  planet_radius_m: 3389500.0     # Mars
  camera_height_m: 2.0           # camera above the ground
mask_type: mask                  # mask (mono8, nonzero = sky: segmentation's mask_sky) | labels
sky_label: 3                     # value of sky in label images (mask_type labels; common/labels.h)
orientation_source: tf           # tf (gravity_frame -> the image's frame) | imu (topic imu, mounted by tf) | parameters
imu_max_age_s: 0.5               # orientation_source imu: the newest orientation may be this far from the image's stamp [s]
gravity_frame: base_footprint    # a frame whose z is up
camera_pitch_deg: 0.0            # orientation_source parameters: camera pitch, + up [deg]
camera_roll_deg: 0.0             # ... and roll [deg]
tf_timeout_s: 0.2                # wait for the orientation at the image's stamp
dem_frame: dem                   # frame of ~fix, ~pose and ~score_map
localize_every_image: true       # false: only on ~localize
min_period_s: 0.0                # images sooner than this after a localization are skipped
queue_size: 5                    # synchroniser queue (and sky masks kept for ~localize)
max_interval_s: 0.05             # image, sky mask and camera_info stamps may differ by this
delineation:
  dbscan: true                   # drop sky / terrain transitions in small clusters
  dbscan_eps_px: 3.5             # DBSCAN neighbourhood radius [px]
  dbscan_min_points: 5           # neighbours (itself included) of a core point
  snap_px: 0                     # move points to the strongest sky-to-terrain step within this many rows; 0: off
  confidence_window_deg: 0.25    # vertical window of the contrast that gives a point's confidence
  confidence_full_contrast: 40.0 # max - min intensity (8-bit) that counts as confidence 1
matching:
  coarse_factor: 8               # azimuth bins pooled for the coarse FFT search
  coarse_minima: 3               # best coarse headings refined per candidate
  min_confidence: 0.0            # skyline points below it are not used
  min_points: 20                 # fewer usable points: no fix
  subgrid: true                  # second-order surface refinement of the best cell
  high_score: 0.5                # candidates with P above it are "good"
  ambiguity_radius_m: 0.0        # runner-up sought beyond this; 0 = 1.5 grid spacings
  max_ambiguity: 0.8             # RMSE best / runner-up above it: rejected
  max_spread_m: 0.0              # spread of the good candidates above it: rejected; 0 = 1.5 grid spacings
  max_rmse_deg: 1.0              # best RMSE above it: rejected
  min_relief_deg: 1.0            # skyline flatter than this (highest - lowest point): rejected as featureless
  threads: 0                     # 0 = all cores
refine:                          # refinement beyond the grid, about the best local maxima of the scores
  method: model                  # model: positions scored on the crest model of one rendered panorama
                                 # per level; grid: a panorama rendered at every position
  levels: 4                      # levels (model: each a third of the span before); 0 = the grid's fix alone
  candidates: 24                 # seeds: best local maxima of the score map (the best refined one wins)
  finalists: 4                   # model: the seeds best after the first level go on to the others
  half: 9                        # each level a (2 half + 1)^2 grid of positions
  reach: 2.0                     # the first level spans +-reach grid spacings about its seed
  max_ambiguity: 0.6             # refined fix: RMSE / best refined seed's beyond the ambiguity radius above it: rejected
  min_skyline_range_m: 1000.0    # median skyline range under this: rejected (near terrain); 0 = no test
  threads: 0                     # seeds (model) or renders (grid) in parallel; 0 = all cores
