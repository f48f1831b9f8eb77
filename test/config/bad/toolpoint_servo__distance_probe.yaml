# expect: servo.distance_from_motion.probe_m
servo:
  distance_from_motion:
    enabled: true
    probe_m: -0.15
