# expect: 'motion.confidence': must be in
depot_map: /maps/depot
mask_source: none
motion: {confidence: 1.5}
