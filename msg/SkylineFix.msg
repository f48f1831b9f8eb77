# Global position and heading from matching an image's skyline against skylines rendered from a
# DEM on a grid of candidate positions (skyline-localization paper).
Header header                               # stamp of the query image; frame_id = DEM frame (dem, local ENU)

geometry_msgs/PoseWithCovariance pose       # camera position [m] in the DEM frame (z = terrain height plus
                                            # camera height) and heading as a yaw about +z; covariance [m^2,
                                            # rad^2] from the spread of the best-scoring candidates
float64 heading_rad                         # yaw of the camera's optical axis about +z (up), REP 103:
                                            # 0 = east, pi/2 = north, counter-clockwise, in (-pi, pi]
float64 score                               # matching cost of the best candidate [rad, mean absolute
                                            # skyline elevation difference]; lower is better
float64 second_score                        # best cost among candidates farther than the ambiguity radius
float64 ambiguity                           # score / second_score in (0, 1]: near 1 = ambiguous fix
uint32 candidates                           # candidate positions evaluated
uint32 skyline_points                       # skyline columns of the query used (confidence above threshold)
bool accepted                               # fix passed the configured score and ambiguity thresholds
string message                              # why it was rejected, or a summary
