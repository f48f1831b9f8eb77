// The simulated arm of the toolpoint servo: moves in the camera frame, the workspace clip, the
// plane geometry of contextToTool, and renders that agree with that geometry.
#include <chrono>
#include <iostream>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "ncc.h"
#include "planetary_perception/world/simulated_arm.h"

using namespace planetary_perception;
using namespace planetary_perception::world;

namespace {

// Small images: the geometry does not depend on the size, and the test stays fast.
SimulatedArmConfig smallConfig() {
  SimulatedArmConfig c;
  c.context_width = c.tool_width = 320;
  c.context_height = c.tool_height = 240;
  c.surface_half_size_m = 0.5;
  return c;
}

std::unique_ptr<SimulatedArm> makeArm(const SimulatedArmConfig& c) {
  auto arm = SimulatedArm::create(c);
  if (!arm.ok()) ADD_FAILURE() << arm.error();
  return arm.ok() ? std::move(arm.value()) : nullptr;
}

using test::ncc;

}  // namespace

TEST(SimulatedArm, RejectsUnusableConfigs) {
  SimulatedArmConfig c = smallConfig();
  c.tool_hfov_deg = 0;
  EXPECT_FALSE(SimulatedArm::create(c).ok());
  c = smallConfig();
  c.workspace_min.z() = 0.0;  // the camera could touch the rock
  const auto arm = SimulatedArm::create(c);
  ASSERT_FALSE(arm.ok());
  EXPECT_NE(arm.error().find("workspace_min.z"), std::string::npos) << arm.error();
}

TEST(SimulatedArm, MovesInTheCameraFrameAndClipsToTheWorkspace) {
  const auto arm = makeArm(smallConfig());
  ASSERT_TRUE(arm);
  ASSERT_TRUE(arm->setToolPose(SimulatedArm::downLooking(0.1, -0.2, 0.7, 0.0)));
  // Optical x is base +x, optical y (image down) is base -y, optical z (forward) is down.
  Pose delta = Pose::Identity();
  delta.translation() = Eigen::Vector3d(0.01, 0.02, 0.3);
  EXPECT_TRUE(arm->move(delta));
  EXPECT_TRUE(arm->toolPose().translation().isApprox(Eigen::Vector3d(0.11, -0.22, 0.4), 1e-12));
  // Rolled by +90 degrees, optical x points along base -y.
  ASSERT_TRUE(arm->setToolPose(SimulatedArm::downLooking(0, 0, 0.5, M_PI / 2)));
  delta.translation() = Eigen::Vector3d(0.1, 0, 0);
  EXPECT_TRUE(arm->move(delta));
  EXPECT_TRUE(arm->toolPose().translation().isApprox(Eigen::Vector3d(0, -0.1, 0.5), 1e-12));
  // A move below the workspace stops at its floor, keeps x, y and the orientation, and says so.
  const Eigen::Matrix3d R = arm->toolPose().linear();
  delta.translation() = Eigen::Vector3d(0, 0, 0.9);
  EXPECT_FALSE(arm->move(delta));
  EXPECT_NEAR(arm->toolPose().translation().z(), smallConfig().workspace_min.z(), 1e-12);
  EXPECT_NEAR(arm->toolPose().translation().y(), -0.1, 1e-12);
  EXPECT_TRUE(arm->toolPose().linear().isApprox(R, 1e-12));
  EXPECT_FALSE(arm->setToolPose(SimulatedArm::downLooking(2.0, 0, 0.5, 0)));
  EXPECT_NEAR(arm->toolPose().translation().x(), smallConfig().workspace_max.x(), 1e-12);
}

TEST(SimulatedArm, ContextToToolIsThePlaneSimilarity) {
  const auto arm = makeArm(smallConfig());
  ASSERT_TRUE(arm);
  const PinholeCamera& cc = arm->contextCamera();
  const Eigen::Vector2d centre(cc.cx(), cc.cy());
  EXPECT_TRUE(arm->surfacePoint(centre).isApprox(Eigen::Vector3d(0, 0, 0), 1e-9));
  // Over the point a context pixel sees, the toolpoint camera sees it at its centre.
  const Eigen::Vector2d px(250, 60);
  const Eigen::Vector3d p = arm->surfacePoint(px);
  EXPECT_NEAR(p.z(), 0, 1e-12);
  ASSERT_TRUE(arm->setToolPose(SimulatedArm::downLooking(p.x(), p.y(), 0.5, 0.3)));
  const PinholeCamera& tc = arm->toolCamera();
  EXPECT_TRUE(arm->contextToTool(px).isApprox(Eigen::Vector2d(tc.cx(), tc.cy()), 1e-9));
  // Scale: context distance / tool distance (same fields of view and widths); rotation: the roll.
  const Eigen::Vector2d a = arm->contextToTool(px), b = arm->contextToTool(px + Eigen::Vector2d(10, 0));
  EXPECT_NEAR((b - a).norm(), 10 * 1.5 / 0.5, 1e-6);
  EXPECT_NEAR(std::abs(std::atan2((b - a).y(), (b - a).x())), 0.3, 1e-9);
}

TEST(SimulatedArm, RendersAgreeWithTheGeometry) {
  SimulatedArmConfig c = smallConfig();
  const auto arm = makeArm(c);
  ASSERT_TRUE(arm);
  ASSERT_TRUE(arm->setToolPose(SimulatedArm::downLooking(0.03, -0.02, 0.6, 0.4)));
  const auto t0 = std::chrono::steady_clock::now();
  const cv::Mat tool = arm->renderTool();
  const auto t1 = std::chrono::steady_clock::now();
  const cv::Mat context = arm->renderContext();
  std::cout << "render " << tool.cols << "x" << tool.rows
            << " toolpoint view: " << std::chrono::duration<double>(t1 - t0).count() << " s\n";
  ASSERT_EQ(tool.type(), CV_8UC1);
  ASSERT_EQ(context.type(), CV_8UC3);
  EXPECT_EQ(tool.size(), cv::Size(c.tool_width, c.tool_height));
  // Fresh noise per view, the same scene.
  const cv::Mat again = arm->renderTool();
  EXPECT_GT(cv::norm(tool, again, cv::NORM_L1), 0.0);
  EXPECT_GT(ncc(tool, again, cv::Mat()), 0.9);

  // The context warped by contextToTool lines up with the toolpoint view (same sun); shifted by
  // 20 toolpoint pixels (4 cm on the rock, 8 context pixels) it no longer does.
  const cv::Point2f src[3] = {{50, 50}, {250, 60}, {120, 200}};
  cv::Point2f dst[3];
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d d = arm->contextToTool(Eigen::Vector2d(src[i].x, src[i].y));
    dst[i] = cv::Point2f(static_cast<float>(d.x()), static_cast<float>(d.y()));
  }
  const cv::Mat A = cv::getAffineTransform(src, dst);
  cv::Mat grey, warped, mask, shifted;
  cv::cvtColor(context, grey, cv::COLOR_BGR2GRAY);
  cv::warpAffine(grey, warped, A, tool.size(), cv::INTER_LINEAR);
  cv::warpAffine(cv::Mat(grey.size(), CV_8U, cv::Scalar(255)), mask, A, tool.size(), cv::INTER_NEAREST);
  cv::erode(mask, mask, cv::Mat(), cv::Point(-1, -1), 3);
  ASSERT_GT(cv::countNonZero(mask), 20000);
  cv::Mat blurred;
  cv::GaussianBlur(tool, blurred, cv::Size(0, 0), 1.2);  // the context is 2.5 times coarser
  cv::Mat A_shift = A.clone();
  A_shift.at<double>(0, 2) += 20;
  cv::warpAffine(grey, shifted, A_shift, tool.size(), cv::INTER_LINEAR);
  const double aligned = ncc(warped, blurred, mask), misaligned = ncc(shifted, blurred, mask);
  std::cout << "simulated arm NCC aligned " << aligned << ", shifted 20 px " << misaligned << "\n";
  EXPECT_GT(aligned, 0.7);
  EXPECT_LT(misaligned, aligned - 0.2);
}
