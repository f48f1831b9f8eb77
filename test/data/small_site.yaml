# A 16 m x 16 m synthetic site for the sequence tests (SceneConfig keys; the rest default).
seed: 5
size_x_m: 16
size_y_m: 16
resolution_m: 0.05
dune_amplitude_m: 0.2
dune_wavelength_m: 8
ripple_amplitude_m: 0.01
ripple_wavelength_m: 0.6
rocks_per_m2: 0.2
rock_min_diameter_m: 0.15
rock_max_diameter_m: 0.8
pebbles_per_m2: 0.5
craters: 2
mounds: 1
tube: false
