// The tube-level error metric of the tube-localization paper (Mars Sample Return), Eq. (13):
//
//   T_T_That = inverse(T_Cj_T) * T_Cj_Chatj * T_Cj_T
//
// where T_Cj_T is the ground-truth pose of the tube T in camera j, and T_Cj_Chatj the error of the
// estimated camera j (= T_Cj_Ci * T_Ci_Chatj, Eq. 7: ground truth times feature matching).
// The "virtual tube" That is where the gripper would go. A camera error of a few degrees with no
// translation error still moves a tube 2 m away by centimetres: this metric says so, the camera
// error alone does not.
#pragma once

#include "planetary_perception/common/se3.h"

namespace planetary_perception {

struct TubeError {
  Pose T_tube_virtualtube;  ///< T_T_That of Eq. (13)
  double translation_m;     ///< L2 norm of the translation of T_T_That
  double rotation_rad;      ///< absolute angle of the axis-angle form of the rotation of T_T_That
};

/// Eq. (13) from the camera error T_Cj_Chatj and the ground-truth tube pose T_Cj_T.
TubeError tubeError(const Pose& T_cam_tube, const Pose& T_cam_estimatedcam);

/// Eq. (7) then (13): camera i and j ground truth (any common frame, e.g. map {O}), the estimate
/// T_Ci_Chatj from feature matching, and the tube's ground-truth pose in that common frame.
TubeError tubeErrorFromEstimate(const Pose& T_world_cami, const Pose& T_world_camj, const Pose& T_cami_estimatedcamj,
                                const Pose& T_world_tube);

}  // namespace planetary_perception
