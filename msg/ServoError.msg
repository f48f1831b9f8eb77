# Remaining error of the toolpoint servo, from one registration of the toolpoint camera image onto
# the context image, expressed against the target view (the region of interest at the toolpoint
# camera's image size): zero when the camera sees exactly the target.
Header header                               # stamp of the toolpoint camera image; frame_id = toolpoint_camera_optical_frame
float64 scale_error                         # s - 1 of the current view against the target view, unitless (> 0: too far)
float64 rotation_error_rad                  # theta of the current view against the target view [rad], as Registration2D's rotation
float64 translation_u_px                    # where the target view's centre lies in the current view, minus the image centre,
float64 translation_v_px                    #   u right and v down [px of the toolpoint image]
float64 translation_error_px                # hypot(translation_u_px, translation_v_px) [px]
float64 translation_error_m                 # the same on the surface, at distance_m: 2 d tan(hfov / 2) / width per px [m]
float64 distance_m                          # current estimate of the toolpoint camera's distance to the surface [m]
