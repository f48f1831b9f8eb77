# Remaining error of the toolpoint servo, from the latest registration of the toolpoint camera
# image against the target.
Header header                               # stamp of the toolpoint camera image; frame_id = toolpoint_camera_optical_frame
float64 scale_error                         # |s - 1|, unitless
float64 rotation_error_rad                  # |theta| [rad]
float64 translation_error_px                # distance of the target from the toolpoint's pixel [px]
float64 translation_error_m                 # same, on the surface, at the estimated distance [m]
