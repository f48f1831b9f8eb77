#include <cmath>

#include <gtest/gtest.h>

#include "planetary_perception/common/se3.h"

using namespace planetary_perception;

TEST(Se3, RpyOfAQuarterTurnAboutZ) {
  // Yaw 90 deg maps x to y: by hand, R = [0 -1 0; 1 0 0; 0 0 1].
  const Pose T = poseFromXyzRpy({1, 2, 3}, {0, 0, M_PI / 2});
  const Eigen::Vector3d p = T * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR(p.x(), 1.0, 1e-12);
  EXPECT_NEAR(p.y(), 3.0, 1e-12);
  EXPECT_NEAR(p.z(), 3.0, 1e-12);
}

TEST(Se3, RpyOrderIsZYXFixedAxes) {
  // roll 90 then yaw 90 (fixed axes): z -> (roll) -y -> (yaw) x. So R * z = x.
  const Pose T = poseFromXyzRpy({0, 0, 0}, {M_PI / 2, 0, M_PI / 2});
  const Eigen::Vector3d z = T.linear() * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR((z - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
}

TEST(Se3, RpyRoundTrip) {
  for (double r : {-2.0, -0.3, 0.0, 1.1, 3.0})
    for (double p : {-1.4, 0.0, 0.7})
      for (double y : {-3.0, 0.2, 2.5}) {
        const Eigen::Vector3d rpy(r, p, y);
        const Eigen::Vector3d back = rpyFromRotation(poseFromXyzRpy({0, 0, 0}, rpy).linear());
        EXPECT_NEAR((back - rpy).norm(), 0.0, 1e-9) << r << " " << p << " " << y;
      }
}

TEST(Se3, ExpLogOfKnownRotation) {
  // 60 deg about (1, 1, 0)/sqrt(2).
  const Eigen::Vector3d w = M_PI / 3 * Eigen::Vector3d(1, 1, 0).normalized();
  const Eigen::Matrix3d R = expSO3(w);
  // Rodrigues by hand: the axis is fixed, a vector perpendicular to it turns by 60 deg.
  EXPECT_NEAR((R * Eigen::Vector3d(1, 1, 0) - Eigen::Vector3d(1, 1, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((R * Eigen::Vector3d::UnitZ()).dot(Eigen::Vector3d::UnitZ()), 0.5, 1e-12);
  EXPECT_NEAR((logSO3(R) - w).norm(), 0.0, 1e-12);
}

TEST(Se3, RotationAngleIsStableNearZeroAndPi) {
  EXPECT_NEAR(rotationAngle(expSO3({1e-9, 0, 0})), 1e-9, 1e-15);
  EXPECT_NEAR(rotationAngle(expSO3({0, M_PI - 1e-9, 0})), M_PI - 1e-9, 1e-9);
  EXPECT_NEAR(rotationAngle(Eigen::Vector3d(-1, -1, 1).asDiagonal()), M_PI, 1e-12);  // 180 deg about z
  EXPECT_EQ(rotationAngle(Eigen::Matrix3d::Identity()), 0.0);
}

TEST(Se3, SkewIsCrossProduct) {
  const Eigen::Vector3d a(1, -2, 3), b(0.5, 4, -1);
  EXPECT_NEAR((skew(a) * b - a.cross(b)).norm(), 0.0, 1e-12);
}

TEST(Se3, ValidityChecks) {
  EXPECT_TRUE(isRotation(Eigen::Matrix3d::Identity()));
  EXPECT_FALSE(isRotation(Eigen::Vector3d(1, 1, -1).asDiagonal()));  // reflection
  EXPECT_FALSE(isRotation(2.0 * Eigen::Matrix3d::Identity()));
  Pose T = Pose::Identity();
  EXPECT_TRUE(isValidPose(T));
  T.translation().x() = std::nan("");
  EXPECT_FALSE(isValidPose(T));
}

TEST(Se3, PoseDistance) {
  const Pose A = poseFromXyzRpy({1, 0, 0}, {0, 0, 0.1});
  const Pose B = poseFromXyzRpy({1, 0.3, 0.4}, {0, 0, 0.1});
  // Same rotation: the translation distance is |(0, 0.3, 0.4)| = 0.5 whatever the rotation.
  const PoseDistance d = poseDistance(A, B);
  EXPECT_NEAR(d.translation_m, 0.5, 1e-12);
  EXPECT_NEAR(d.rotation_rad, 0.0, 1e-12);
}
