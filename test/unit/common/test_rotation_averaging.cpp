#include <cmath>

#include <gtest/gtest.h>

#include "planetary_perception/common/rotation_averaging.h"

using namespace planetary_perception;

namespace {
Eigen::Quaterniond aboutZ(double angle) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
}
}  // namespace

TEST(RotationAveraging, SymmetricPairAveragesToTheMiddle) {
  // +-20 deg about z average to identity; M = sum q q^T is diagonal here, by hand.
  auto mean = averageQuaternions({aboutZ(0.35), aboutZ(-0.35)});
  ASSERT_TRUE(mean.ok());
  EXPECT_NEAR(mean->angularDistance(Eigen::Quaterniond::Identity()), 0.0, 1e-12);
}

TEST(RotationAveraging, SignOfEachQuaternionDoesNotMatter) {
  Eigen::Quaterniond a = aboutZ(0.2), b = aboutZ(0.4);
  b.coeffs() = -b.coeffs();  // same rotation
  auto mean = averageQuaternions({a, b});
  ASSERT_TRUE(mean.ok());
  // Arithmetic mean of the raw coefficients would give nonsense; Markley gives 0.3 rad.
  EXPECT_NEAR(mean->angularDistance(aboutZ(0.3)), 0.0, 1e-12);
  EXPECT_GE(mean->w(), 0.0);
}

TEST(RotationAveraging, WeightsPullTheMean) {
  // Weights 3:1 at 0 and 0.4 rad about z. With q = (0, 0, sin a, cos a) for half-angle a,
  // M restricted to (z, w) is sum w/2 [1 - cos 2a, sin 2a; sin 2a, 1 + cos 2a], whose top
  // eigenvector has half-angle phi with tan 2 phi = sum w sin 2a / sum w cos 2a. So the mean's
  // full angle is atan2(sum w sin theta, sum w cos theta) = atan2(sin 0.4, 3 + cos 0.4).
  const double expected = std::atan2(std::sin(0.4), 3.0 + std::cos(0.4));  // full angle
  auto mean = averageQuaternions({aboutZ(0.0), aboutZ(0.4)}, {3.0, 1.0});
  ASSERT_TRUE(mean.ok());
  EXPECT_NEAR(mean->angularDistance(aboutZ(expected)), 0.0, 1e-12);
  EXPECT_NEAR(expected, 0.0990, 1e-4);
}

TEST(RotationAveraging, NoisySamplesAverageNearTruth) {
  const Eigen::Quaterniond truth(Eigen::AngleAxisd(0.8, Eigen::Vector3d(1, 2, 3).normalized()));
  std::vector<Eigen::Quaterniond> q;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d(std::cos(i), std::sin(i), 0.3 * i - 1).normalized();
    // Pairs of opposite perturbations cancel to first order.
    q.push_back(truth * Eigen::Quaterniond(Eigen::AngleAxisd(0.02, axis)));
    q.push_back(truth * Eigen::Quaterniond(Eigen::AngleAxisd(-0.02, axis)));
  }
  auto mean = averageQuaternions(q);
  ASSERT_TRUE(mean.ok());
  EXPECT_LT(mean->angularDistance(truth), 1e-4);
}

TEST(RotationAveraging, BadInputFailsWithAReason) {
  EXPECT_FALSE(averageQuaternions({}).ok());
  EXPECT_NE(averageQuaternions({aboutZ(0)}, {1.0, 2.0}).error().find("weights"), std::string::npos);
  EXPECT_FALSE(averageQuaternions({aboutZ(0)}, {-1.0}).ok());
  EXPECT_FALSE(averageQuaternions({Eigen::Quaterniond(0, 0, 0, 0)}).ok());
  EXPECT_FALSE(averageQuaternions({aboutZ(0)}, {0.0}).ok());
}

TEST(RotationAveraging, AveragePosesMeansTranslations) {
  auto mean = averagePoses({poseFromXyzRpy({0, 0, 0}, {0, 0, 0.1}), poseFromXyzRpy({2, 4, -2}, {0, 0, -0.1})});
  ASSERT_TRUE(mean.ok());
  EXPECT_NEAR((mean->translation() - Eigen::Vector3d(1, 2, -1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(rotationAngle(mean->linear()), 0.0, 1e-12);
}
