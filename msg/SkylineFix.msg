# Global position and heading from matching an image's skyline against skylines rendered from a
# DEM on a grid of candidate positions (skyline-localization paper). Published for every image the
# node localizes, accepted or not; `message` says why a fix was rejected or could not be made.
Header header                               # stamp of the query image; frame_id = DEM frame (dem, local ENU)

geometry_msgs/PoseWithCovariance pose       # camera position [m] in the DEM frame (refined beyond the grid; z = terrain
                                            # height plus the database's camera height) and heading as a yaw about
                                            # +z (no pitch or roll); covariance [m^2, rad^2] in ROS order: x, y and
                                            # yaw (index 35) from the match, 1e6 on z, roll and pitch (not
                                            # measured). Identity and zero when no candidate matched
float64 heading_rad                         # yaw of the camera's optical axis about +z (up), REP 103:
                                            # 0 = east, pi/2 = north, counter-clockwise, in (-pi, pi]
float64 score                               # confidence-weighted RMSE of the skyline elevations against the best
                                            # candidate at its best heading [rad]; lower is better
float64 second_score                        # the same for the best candidate beyond the ambiguity radius [rad]
float64 ambiguity                           # score / second_score in (0, 1]: near 1 = ambiguous fix
float64 skyline_range_m                     # median range of the matched skyline seen from the fix [m]; near
                                            # terrain (short) cannot place the camera. 0 without refinement
uint32 candidates                           # candidate positions evaluated (valid ones of the database)
uint32 skyline_points                       # skyline columns of the query used (confidence above 0 and at
                                            # least matching/min_confidence)
bool accepted                               # the fix passed the acceptance tests (RMSE, ambiguity, spread)
string message                              # why it was rejected or not made, or a summary
float64 processing_time_s                   # wall time from the image to this message, refinement included [s]
