# expect: 'servo.max_distance_m': must be larger than min_distance_m
servo:
  min_distance_m: 2.0
  max_distance_m: 1.0
