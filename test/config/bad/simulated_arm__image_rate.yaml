# expect: 'image_rate_hz': must be in [0.01, 100]
image_rate_hz: 0
