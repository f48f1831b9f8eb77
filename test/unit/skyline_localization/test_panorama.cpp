#include <cmath>

#include <gtest/gtest.h>

#include "planetary_perception/skyline_localization/panorama.h"

namespace sk = planetary_perception::skyline;

namespace {

constexpr double kDeg = M_PI / 180;

/// A flat plain of height 0 with a cone of height H and radius Rc centred at (0, 0).
sk::Dem coneDem(double H, double Rc, double size_m, double cell_m) {
  sk::Dem dem;
  const int n = static_cast<int>(std::lround(size_m / cell_m)) + 1;
  dem.cell_m = cell_m, dem.x0_m = -(n - 1) * cell_m / 2, dem.y_max_m = (n - 1) * cell_m / 2;
  dem.height = cv::Mat(n, n, CV_32FC1);
  dem.height.forEach<float>([&](float& z, const int* p) {
    const double r = std::hypot(dem.x0_m + p[1] * cell_m, dem.y_max_m - p[0] * cell_m);
    z = static_cast<float>(std::max(0.0, H * (1 - r / Rc)));
  });
  dem.fingerprint();
  return dem;
}

double binOf(const sk::Panorama& p, double yaw_deg) {
  return p.elevation_rad[static_cast<int>(std::lround(yaw_deg * kDeg / p.azimuth_step_rad)) % p.bins()];
}

TEST(Panorama, ConeAppearsAtItsAnalyticElevationAndRange) {
  const double H = 500, Rc = 1000, D = 3000, h = 2;
  const sk::Dem dem = coneDem(H, Rc, 12000, 10);
  sk::PanoramaOptions o;
  o.camera_height_m = h;
  o.view_horizon_m = 5000;
  const sk::PanoramaRenderer renderer(dem, o);
  // Eye 3 km west of the cone: looking east (yaw 0) the apex stands at atan((H - h) / D).
  const auto pano = renderer.render(-D, 0);
  ASSERT_TRUE(pano) << pano.error();
  ASSERT_EQ(pano->bins(), 7200);
  EXPECT_NEAR(binOf(*pano, 0), std::atan((H - h) / D), 0.02 * kDeg);
  EXPECT_NEAR(pano->range_m[0], D, 15);
  // 10 degrees off the axis the ray passes the apex at 3000 sin 10 = 521 m: the cone's flank there
  // is highest at the ray's closest approach, height H (1 - 521 / Rc) = 240 m at 2954 m.
  const double off = 10 * kDeg, closest = D * std::sin(off);
  double expected = -1;
  for (double t = 1000; t < 4000; t += 0.5) {  // the exact maximum along that ray
    const double x = -D + t * std::cos(off), y = t * std::sin(off);
    expected = std::max(expected, std::atan((H * std::max(0.0, 1 - std::hypot(x, y) / Rc) - h) / t));
  }
  EXPECT_GT(closest, 500);
  EXPECT_NEAR(binOf(*pano, 10), expected, 0.02 * kDeg);
  // Looking west over the plain: the ground at the DEM's edge 3 km away, 2 m below the eye.
  EXPECT_NEAR(binOf(*pano, 180), std::atan(-h / 3000), 0.01 * kDeg);
  // Symmetric about the axis.
  EXPECT_NEAR(binOf(*pano, 10), binOf(*pano, 350), 0.01 * kDeg);
}

TEST(Panorama, PlanetaryCurvatureLowersTheHorizonAsExpected) {
  sk::Dem flat = coneDem(0, 1, 12000, 50);
  sk::PanoramaOptions o;
  o.camera_height_m = 2;
  o.curvature = true;
  o.view_horizon_m = 5000;
  const auto pano = sk::PanoramaRenderer(flat, o).render(0, 0);
  ASSERT_TRUE(pano);
  // On a sphere the horizon dips by sqrt(2 h / R) (at sqrt(2 R h) = 3.7 km, inside the view horizon).
  const double dip = std::sqrt(2 * 2 / o.planet_radius_m);
  for (double yaw : {0.0, 45.0, 123.0, 270.0}) EXPECT_NEAR(binOf(*pano, yaw), -dip, 0.002 * kDeg) << yaw;
  EXPECT_NEAR(pano->range_m[0], std::sqrt(2 * o.planet_radius_m * 2), 60);
}

TEST(Panorama, SkippingMatchesExhaustiveSampling) {
  // A rough terrain: the pyramid may skip only what cannot be seen.
  sk::Dem dem = coneDem(0, 1, 4000, 20);
  dem.height.forEach<float>([&](float& z, const int* p) {
    z = static_cast<float>(80 * std::sin(p[0] * 0.21) * std::cos(p[1] * 0.13) + 0.2 * p[1]);
  });
  sk::PanoramaOptions o;
  o.azimuth_step_deg = 1;
  const sk::PanoramaRenderer renderer(dem, o);
  const auto pano = renderer.render(150, -230);
  ASSERT_TRUE(pano);
  const double eye = dem.heightAt(150, -230) + o.camera_height_m;
  for (int i = 0; i < pano->bins(); i += 7) {
    const double yaw = i * pano->azimuth_step_rad;
    double best = -M_PI / 2;
    for (double t = 1; t < o.view_horizon_m; t += 1) {
      const double z = dem.heightAt(150 + t * std::cos(yaw), -230 + t * std::sin(yaw));
      if (std::isnan(z)) break;
      best = std::max(best, std::atan((z - eye) / t));
    }
    EXPECT_NEAR(pano->elevation_rad[i], best, 0.05 * kDeg) << "yaw " << i;
  }
}

TEST(Panorama, OffTheDemFailsAndTheMaskShowsTerrainBelowTheSkyline) {
  const sk::Dem dem = coneDem(500, 1000, 6000, 20);
  const sk::PanoramaRenderer renderer(dem, {});
  EXPECT_FALSE(renderer.render(1e5, 0));
  const auto pano = renderer.render(-2500, 0);
  const cv::Mat mask = sk::terrainMask(*pano, 720, 181, -10, 20);
  // Compass east (column 180) shows the cone up to about 11 degrees; compass west only the plain.
  const int row_cone = 181 - 1 - static_cast<int>((std::atan(498.0 / 2500) / kDeg + 10) / 30 * 180);
  EXPECT_EQ(mask.at<std::uint8_t>(row_cone + 3, 180), 255);
  EXPECT_EQ(mask.at<std::uint8_t>(row_cone - 3, 180), 0);
  EXPECT_EQ(mask.at<std::uint8_t>(120, 540), 0);  // 0 degrees, west: sky
  EXPECT_EQ(mask.at<std::uint8_t>(125, 540), 255);
}

}  // namespace
