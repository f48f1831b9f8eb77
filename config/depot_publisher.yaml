# The synthetic depot that depot_publisher shows. `dataset` is set by the launch file
# (default: the embedded demo depot, data/demo_depot, made by `make demo`).
density: dense
reference_light: all
reference_rig: grasshopper
reference_height_m: 1.6
reference_distance_m: 1.0
fetch_capture: dense_d100_a080_h160_east_grasshopper
rate_hz: 1.0
camera_namespace: fetch_camera
