# A 2-D similarity registration of a query image onto a reference image (toolpoint-registration
# paper): p_reference = s * R(theta) * p_query + t, in pixels (u right, v down, (0, 0) the centre
# of the top-left pixel) of the full-resolution images. For the toolpoint servo the query is the
# toolpoint camera's image and the reference the context (mast) camera's image.
Header header                               # stamp of the query image; frame_id = the reference image's (context camera optical frame)

uint8 SUCCESS = 0
uint8 TOO_FEW_CORRESPONDENCES = 1
uint8 NO_CONSENSUS = 2                      # MSAC found no model with enough inliers
uint8 CRITERIA_FAILED = 3                   # transform found but outside the match criteria
uint8 BAD_INPUT = 4                         # unusable images, or no registration made
uint8 status
string message                              # why, when status is not SUCCESS; on success, how when not directly (the view chain)

string method                               # seqslam, sift, orb, akaze
float64 scale                               # s, unitless: reference pixels per query pixel
float64 rotation_rad                        # theta [rad], the angle of R = [cos -sin; sin cos] in (u, v)
float64 translation_x_px                    # t_u [px of the reference]
float64 translation_y_px                    # t_v [px of the reference]
float64[6] affine                           # [s cos, -s sin, t_u; s sin, s cos, t_v], row-major 2x3
float64 residual_scale                      # scale of the residual (prior^-1 o estimate) the match criteria judge, unitless
float64 residual_rotation_rad               # its rotation [rad]
uint32 correspondences                      # candidate correspondences given to MSAC
uint32 inliers                              # MSAC inliers
bool matched                                # passes the paper's match criteria (scale, rotation, translation, inliers)
float64 processing_time_s                   # wall time of the registration [s]
