# expect: 'rate_hz': must be in [0.01, 100]
queries: /data/queries
dem: /data/dem.tif
rate_hz: 0
