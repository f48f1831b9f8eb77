# A 2-D similarity registration of a source image onto a target image (toolpoint-registration
# paper): p_target = s * R(theta) * p_source + t, pixels (u right, v down) of the full-resolution images.
Header header                               # stamp and frame_id of the target image

uint8 SUCCESS = 0
uint8 TOO_FEW_CORRESPONDENCES = 1
uint8 NO_CONSENSUS = 2                      # MSAC found no model with enough inliers
uint8 CRITERIA_FAILED = 3                   # transform found but outside the match criteria
uint8 BAD_INPUT = 4
uint8 status
string message

string method                               # seqslam, sift, orb, akaze
float64 scale                               # s, unitless (after pre-scaling by focal length and distance)
float64 rotation_rad                        # theta, counter-clockwise in the image as displayed
float64 translation_x_px                    # t_u [px]
float64 translation_y_px                    # t_v [px]
float64[6] affine                           # [s cos, -s sin, t_u; s sin, s cos, t_v], row-major 2x3
uint32 correspondences                      # candidate correspondences given to MSAC
uint32 inliers                              # MSAC inliers
bool matched                                # passes the paper's match criteria (scale, rotation, translation)
