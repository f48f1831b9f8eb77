# expect: 'dense_map.occupancy.prob_hit': must be in
dense_map:
  occupancy:
    prob_hit: 0.3
