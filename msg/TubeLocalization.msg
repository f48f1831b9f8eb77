# Terrain-relative localization of the Fetch camera against the nearest Mars 2020 reference stereo
# pair, and the tube poses that follow (tube-localization paper, Eq. 5):
#   T_fetchcam_tube = T_fetchcam_m2020cam * T_m2020cam_map * T_map_tube
Header header                               # stamp of the Fetch stereo pair; frame_id = Fetch left
                                            # camera optical frame (e.g. fetch_camera_left_optical_frame)

uint8 SUCCESS = 0
uint8 NO_REFERENCE = 1                      # no reference pair near enough / depot map empty
uint8 TOO_FEW_MATCHES = 2                   # fewer circular matches than the configured minimum
uint8 RANSAC_FAILED = 3                     # no consensus set large enough
uint8 NOT_CONVERGED = 4                     # reprojection-error refinement did not converge
uint8 BAD_INPUT = 5                         # images or camera_info unusable (see message)
uint8 status
string message                              # what happened, in words a person can act on

string reference_frame                      # optical frame of the matched reference camera, m2020_camera_<k>
uint32 reference_index                      # index k of the reference pair in the depot map
geometry_msgs/PoseWithCovariance T_fetchcam_m2020cam  # pose of the reference camera in the Fetch
                                            # camera frame [m, rad^2 covariance as in TubePose]
TubePose[] tubes                            # every tube of the depot map, in the Fetch camera frame

uint32 fetch_features                       # SIFT features on rock pixels of the Fetch left image
uint32 reference_features                   # same for the reference left image
uint32 circular_matches                     # four-way matches that close the circle (Eq. 6)
uint32 guided_matches                       # matches the first motion predicts (guided passes, beyond
                                            # the paper), which the result comes from; 0: not used
bool light_channel                          # the matches are of the light channel's features (log
                                            # high-pass, beyond the paper), tried when the plain ones were weak
uint32 inliers                              # RANSAC inliers kept for refinement
float64 reprojection_rms_px                 # RMS reprojection error of the inliers after refinement [px]
float64 processing_time_s                   # wall time from receiving the pair to this result [s]
