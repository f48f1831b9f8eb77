#include <cmath>

#include <gtest/gtest.h>

#include "planetary_perception/common/tube_error.h"

using namespace planetary_perception;

TEST(TubeError, PerfectEstimateHasNoError) {
  const Pose T_cam_tube = poseFromXyzRpy({0.2, 0.1, 2.0}, {0.1, -0.3, 1.0});
  const TubeError e = tubeError(T_cam_tube, Pose::Identity());
  EXPECT_NEAR(e.translation_m, 0.0, 1e-12);
  EXPECT_NEAR(e.rotation_rad, 0.0, 1e-12);
}

TEST(TubeError, PureCameraTranslationMovesTubeByTheSameDistance) {
  // Tube 2 m ahead, rotated; camera error 3 mm along x: the tube moves 3 mm (rotation does not
  // change a distance).
  const Pose T_cam_tube = poseFromXyzRpy({0, 0, 2.0}, {0.4, 0.2, -0.7});
  const TubeError e = tubeError(T_cam_tube, poseFromXyzRpy({0.003, 0, 0}, {0, 0, 0}));
  EXPECT_NEAR(e.translation_m, 0.003, 1e-12);
  EXPECT_NEAR(e.rotation_rad, 0.0, 1e-12);
}

TEST(TubeError, SmallCameraRotationMovesAFarTubeByArcLength) {
  // Camera error: 1 deg about the camera's y axis, no translation. Tube 2 m ahead on the optical
  // axis, aligned with the camera. By hand: T_T_That = (R_y(1 deg), (I - R)^T... ) -> the tube moves
  // on a circle of radius 2 m: chord 2 * 2 * sin(0.5 deg) = 0.034906 m, rotation 1 deg.
  const double a = M_PI / 180.0;
  const Pose T_cam_tube = poseFromXyzRpy({0, 0, 2.0}, {0, 0, 0});
  const Pose T_cam_err = poseFromXyzRpy({0, 0, 0}, {0, a, 0});
  const TubeError e = tubeError(T_cam_tube, T_cam_err);
  EXPECT_NEAR(e.translation_m, 4.0 * std::sin(a / 2), 1e-12);
  EXPECT_NEAR(e.translation_m, 0.0349053, 1e-6);
  EXPECT_NEAR(e.rotation_rad, a, 1e-12);
  // Explicitly: inverse(T) * E * T with T = trans(0,0,2): translation = R * (0,0,2) - (0,0,2).
  EXPECT_NEAR(e.T_tube_virtualtube.translation().x(), 2.0 * std::sin(a), 1e-12);
  EXPECT_NEAR(e.T_tube_virtualtube.translation().z(), 2.0 * std::cos(a) - 2.0, 1e-12);
}

TEST(TubeError, FromEstimateComposesEq7) {
  // Two cameras in the depot looking at a tube; the estimate of camera j seen from camera i is off
  // by 2 mm along camera j's x axis, so the tube error is 2 mm.
  const Pose T_map_tube = poseFromXyzRpy({1.0, 2.0, 0.0}, {0, 0, 0.3});
  const Pose T_map_ci = poseFromXyzRpy({0.0, 0.5, 1.0}, {-2.0, 0.0, -1.2});
  const Pose T_map_cj = poseFromXyzRpy({2.0, 0.8, 0.8}, {-2.2, 0.1, 2.0});
  const Pose T_cj_err = poseFromXyzRpy({0.002, 0, 0}, {0, 0, 0});
  const Pose T_ci_estcj = T_map_ci.inverse() * T_map_cj * T_cj_err;
  const TubeError e = tubeErrorFromEstimate(T_map_ci, T_map_cj, T_ci_estcj, T_map_tube);
  EXPECT_NEAR(e.translation_m, 0.002, 1e-12);
  EXPECT_NEAR(e.rotation_rad, 0.0, 1e-12);
}
