// The toolpoint servo's geometry against the simulated arm's exact projections: the first prior
// from the cameras' poses maps toolpoint pixels onto the context pixels that see the same surface
// point, the target view of a footprint ROI is what a camera at the standoff sees, crops round
// trip, and the true error is zero at the target and measures a known offset.
#include <cmath>

#include <gtest/gtest.h>

#include "planetary_perception/toolpoint_servoing/servo_geometry.h"
#include "planetary_perception/world/simulated_arm.h"

using namespace planetary_perception;
using namespace planetary_perception::toolpoint;
using world::SimulatedArm;

namespace {

constexpr double kDeg = M_PI / 180.0;

const SimulatedArm& arm() {
  static const std::unique_ptr<SimulatedArm> a = [] {
    world::SimulatedArmConfig c;
    c.context_width = 480, c.context_height = 360;
    c.tool_width = 320, c.tool_height = 240;
    c.tool_hfov_deg = 40.0;
    auto made = SimulatedArm::create(c);
    EXPECT_TRUE(made.ok()) << made.error();
    return std::move(made.value());
  }();
  return *a;
}

Eigen::Vector2d v(const cv::Point2d& p) { return {p.x, p.y}; }

}  // namespace

TEST(ServoGeometry, FirstPriorMapsToolPixelsOntoTheContextPixelsOfTheSameSurfacePoint) {
  const auto& a = arm();
  const double d_context = a.contextPose().translation().z();
  for (const double roll_deg : {0.0, 25.0, -140.0}) {
    const Pose T_base_tool = SimulatedArm::downLooking(0.08, -0.05, 0.55, roll_deg * kDeg);
    const Pose T_context_tool = a.contextPose().inverse() * T_base_tool;
    const auto g = viewGeometry(T_context_tool, a.contextCamera(), d_context, a.toolCamera());
    ASSERT_TRUE(g.ok()) << g.error();
    EXPECT_NEAR(g->tool_distance_m, 0.55, 1e-9);
    EXPECT_NEAR(g->tool_to_context.scale, (a.contextCamera().fx() / d_context) / (a.toolCamera().fx() / 0.55), 1e-12);
    // Scale from focal lengths and distances, rotation from the roll, translation from the principal
    // ray: exact for parallel optical axes over a plane.
    for (const Eigen::Vector2d& context_px : {Eigen::Vector2d(250, 170), Eigen::Vector2d(262, 190)}) {
      const Eigen::Vector3d X = a.surfacePoint(context_px);
      const auto tool_px = a.toolCamera().project(T_base_tool.inverse() * X);
      ASSERT_TRUE(tool_px);
      EXPECT_LT((v(g->tool_to_context.apply(cv::Point2d(tool_px->x(), tool_px->y()))) - context_px).norm(), 1e-6)
          << "roll " << roll_deg;
    }
  }
  // Looking sideways or with the surface behind it: refused, saying why.
  const Pose sideways =
      a.contextPose().inverse() *
      makePose(Eigen::Matrix3d(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX())), Eigen::Vector3d(0, 0, 0.5));
  const auto g = viewGeometry(sideways, a.contextCamera(), d_context, a.toolCamera());
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().find("optical axis"), std::string::npos) << g.error();
  EXPECT_FALSE(viewGeometry(a.contextPose().inverse() * SimulatedArm::downLooking(0, 0, 0.5, 0), a.contextCamera(), 0.2,
                            a.toolCamera())
                   .ok());
}

TEST(ServoGeometry, FootprintRoiIsWhatTheCameraSeesFromTheStandoffAndHasZeroTrueError) {
  const auto& a = arm();
  const double d_context = a.contextPose().translation().z();
  // Standoff chosen so that the footprint is a whole number of context pixels.
  const double k_per_m = (a.contextCamera().fx() / d_context) / a.toolCamera().fx();
  const double standoff = 80.0 / (a.toolCamera().width() * k_per_m);  // an 80 px wide ROI
  const Eigen::Vector2d target(300.0, 140.0);
  const PixelRect roi = footprintRoi(target, a.contextCamera(), d_context, a.toolCamera(), standoff);
  EXPECT_EQ(roi.width, 80);
  EXPECT_EQ(roi.height, 60);
  EXPECT_TRUE(roi.inside(480, 360));
  EXPECT_FALSE((PixelRect{440, 0, 80, 60}).inside(480, 360));
  const Similarity desired = targetViewToContext(roi, a.toolCamera().width(), a.toolCamera().height());
  EXPECT_NEAR(desired.scale, 0.25, 1e-12);
  EXPECT_EQ(desired.rotation_rad, 0.0);
  const cv::Point2d centre = desired.apply(cv::Point2d(0.5 * (320 - 1), 0.5 * (240 - 1)));
  EXPECT_NEAR(centre.x, target.x(), 0.5);
  EXPECT_NEAR(centre.y, target.y(), 0.5);

  // The camera at the standoff over the ROI centre's surface point sees exactly the target view.
  const Eigen::Vector3d X = a.surfacePoint(v(centre));
  const Pose at_target = SimulatedArm::downLooking(X.x(), X.y(), standoff, 0.0);
  const auto zero = trueTargetError(a.contextPose(), a.contextCamera(), at_target, a.toolCamera(), roi);
  ASSERT_TRUE(zero.ok()) << zero.error();
  EXPECT_LT(zero->corner_px, 1e-6);
  EXPECT_LT(zero->centre_m, 1e-9);
  EXPECT_NEAR(zero->scale_error, 0.0, 1e-9);
  EXPECT_NEAR(zero->rotation_rad, 0.0, 1e-9);
  EXPECT_NEAR(zero->distance_m, standoff, 1e-9);
  // 2 cm off, 10 % too high and turned by 5 degrees.
  const Pose off = SimulatedArm::downLooking(X.x() + 0.02, X.y(), 1.1 * standoff, 5 * kDeg);
  const auto e = trueTargetError(a.contextPose(), a.contextCamera(), off, a.toolCamera(), roi);
  ASSERT_TRUE(e.ok()) << e.error();
  EXPECT_NEAR(e->centre_m, 0.02, 1e-9);
  EXPECT_NEAR(e->scale_error, 0.1, 1e-6);  // too far: > 0, as ServoErrors::scale
  EXPECT_NEAR(std::abs(e->rotation_rad), 5 * kDeg, 1e-6);
  EXPECT_GT(e->corner_px, 10.0);
}

TEST(ServoGeometry, CropsContainTheRoiAndThePredictedViewAndRoundTrip) {
  const PixelRect roi{200, 100, 80, 60};
  Similarity prior;
  prior.scale = 0.5, prior.tx = 300, prior.ty = 230;  // a 160 x 120 view at (300, 230)
  const auto crop = referenceCrop(roi, prior, 320, 240, 0.1, 480, 360);
  ASSERT_TRUE(crop.ok()) << crop.error();
  EXPECT_LE(crop->x, 200);
  EXPECT_LE(crop->y, 100);
  EXPECT_EQ(crop->x + crop->width, 480);   // grown past the right edge: clipped
  EXPECT_EQ(crop->y + crop->height, 360);  // and the bottom
  EXPECT_TRUE(crop->inside(480, 360));

  RegistrationPrior p;
  p.query_to_reference = prior;
  const RegistrationPrior in_crop = toCropPrior(p, *crop);
  EXPECT_NEAR(in_crop.query_to_reference.tx, prior.tx - crop->x, 1e-12);
  Registration r;
  r.status = RegistrationStatus::kSuccess;
  r.query_to_reference = in_crop.query_to_reference;
  r.inlier_matches.push_back({cv::Point2f(10, 10), cv::Point2f(5, 7), 0});
  const Registration full = toFullReference(r, *crop);
  EXPECT_NEAR(full.query_to_reference.tx, prior.tx, 1e-9);
  EXPECT_NEAR(full.query_to_reference.ty, prior.ty, 1e-9);
  EXPECT_FLOAT_EQ(full.inlier_matches[0].reference.x, 5.0f + crop->x);

  // A predicted view and an ROI that leave too little of the image: refused.
  Similarity away;
  away.tx = 5000;
  const auto none = referenceCrop(PixelRect{470, 350, 10, 10}, away, 32, 32, 0.0, 480, 360);
  EXPECT_FALSE(none.ok());
}
