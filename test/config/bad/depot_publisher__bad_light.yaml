# expect: 'reference_light': must be one of
dataset: /data/depot
fetch_capture: sparse_d100_a080_h160_east_grasshopper
reference_light: moonlight
