# One sample tube localized in the Fetch camera frame (the header of the enclosing
# TubeLocalization gives the frame and stamp).
string id                                   # tube id of the depot map; tf frame is tube_<id>
geometry_msgs/PoseWithCovariance pose       # T_fetchcam_tube: position [m], orientation (x axis
                                            # along the tube), covariance [m^2, rad^2] in the order
                                            # x y z rot_x rot_y rot_z, row-major
