# expect: 'max_image_px': must be zero or positive
max_image_px: -1
