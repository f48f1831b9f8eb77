#include "planetary_perception/common/tube_error.h"

namespace planetary_perception {

TubeError tubeError(const Pose& T_cam_tube, const Pose& T_cam_estimatedcam) {
  const Pose T_tube_virtualtube = T_cam_tube.inverse() * T_cam_estimatedcam * T_cam_tube;  // Eq. 13
  return {T_tube_virtualtube, T_tube_virtualtube.translation().norm(), rotationAngle(T_tube_virtualtube.linear())};
}

TubeError tubeErrorFromEstimate(const Pose& T_world_cami, const Pose& T_world_camj, const Pose& T_cami_estimatedcamj,
                                const Pose& T_world_tube) {
  const Pose T_camj_cami = T_world_camj.inverse() * T_world_cami;
  const Pose T_camj_estimatedcamj = T_camj_cami * T_cami_estimatedcamj;  // Eq. 7
  const Pose T_camj_tube = T_world_camj.inverse() * T_world_tube;
  return tubeError(T_camj_tube, T_camj_estimatedcamj);
}

}  // namespace planetary_perception
