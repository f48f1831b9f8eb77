# expect: 'dataset': missing (required)
fetch_capture: sparse_d100_a080_h160_east_grasshopper
