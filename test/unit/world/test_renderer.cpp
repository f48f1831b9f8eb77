#include <iostream>

#include <gtest/gtest.h>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/common/labels.h"
#include "planetary_perception/world/renderer.h"
#include "planetary_perception/world/rigs.h"

using namespace planetary_perception;
using namespace planetary_perception::world;

namespace {

SceneConfig depot(std::uint64_t seed = 3) {
  SceneConfig c = SceneConfig::depot(true, seed);
  c.size_x_m = 3.0;
  c.size_y_m = 3.0;
  return c;
}

// A grasshopper pair at 1/8 resolution (306 x 256), 1 m south-east of the tube, 0.8 m up.
struct View {
  Scene scene;
  Renderer renderer;
  StereoCamera rig;
  Pose T_map_cam;
  explicit View(const SceneConfig& cfg, double scale = 0.125)
      : scene(generateScene(cfg)), renderer(scene), rig(makeStereo(*rigSpec("grasshopper"), scale)) {
    const Eigen::Vector3d tube = scene.T_map_tube->translation();
    T_map_cam = lookAt(tube + Eigen::Vector3d(0.7, -0.7, 0.8), tube);
  }
};

}  // namespace

TEST(Renderer, KnownPointProjectsToItsPixelWithItsDepth) {
  View v(depot());
  const auto out = v.renderer.render(v.rig.left(), v.T_map_cam, *Lighting::lab("east"), {});
  // The top of the tube's middle.
  const Pose& T_tube = *v.scene.T_map_tube;
  const Eigen::Vector3d p_map = T_tube * Eigen::Vector3d(0, 0, v.scene.config.tube_diameter_m / 2);
  const Eigen::Vector3d p_cam = v.T_map_cam.inverse() * p_map;
  const auto px = v.rig.left().project(p_cam);
  ASSERT_TRUE(px.has_value());
  const int u = static_cast<int>(std::lround(px->x())), w = static_cast<int>(std::lround(px->y()));
  // look-at: the tube centre projects to the image centre.
  EXPECT_NEAR(u, v.rig.left().cx(), 4);
  EXPECT_EQ(out.labels.at<std::uint8_t>(w, u), labels::kTube);
  // Depth within 2 mm of the point's z (the pixel centre is not exactly the point).
  EXPECT_NEAR(out.depth.at<float>(w, u), p_cam.z(), 0.002);
}

TEST(Renderer, DepthReconstructsTheSurface) {
  View v(depot());
  const auto out = v.renderer.render(v.rig.left(), v.T_map_cam, *Lighting::lab("all"), {});
  int checked = 0;
  for (int y = 0; y < out.depth.rows; y += 7)
    for (int x = 0; x < out.depth.cols; x += 7) {
      if (out.object_id.at<std::int32_t>(y, x) != 0) continue;  // sand only
      const Eigen::Vector3d p = v.T_map_cam * v.rig.left().unproject({x, y}, out.depth.at<float>(y, x));
      if (!v.scene.ground.contains(p.x(), p.y())) continue;
      // The heightfield is flat between samples; the rasterised triangles and the bilinear surface
      // differ by at most a fraction of the relief within one cell.
      EXPECT_NEAR(p.z(), v.scene.ground.height(p.x(), p.y()), 0.002) << x << "," << y;
      ++checked;
    }
  EXPECT_GT(checked, 500);
}

TEST(Renderer, LabelsOfRocksAndSkyAreRight) {
  View v(depot());
  const auto out = v.renderer.render(v.rig.left(), v.T_map_cam, *Lighting::lab("all"), {});
  int rocks_checked = 0;
  for (std::size_t o = 0; o < v.scene.objects.size(); ++o) {
    const SceneObject& obj = v.scene.objects[o];
    if (obj.material != Material::kRock) continue;
    // The rock's highest vertex, nudged towards its centre so that it is on the rock.
    Eigen::Vector3f top = obj.mesh.vertices[0];
    for (const auto& p : obj.mesh.vertices)
      if (p.z() > top.z()) top = p;
    const Eigen::Vector3d p = 0.9 * top.cast<double>() + 0.1 * obj.T_map_object.translation();
    const auto px = v.rig.left().project(v.T_map_cam.inverse() * p);
    if (!px || !v.rig.left().contains(*px)) continue;
    const int x = static_cast<int>(std::lround(px->x())), y = static_cast<int>(std::lround(px->y()));
    if (out.object_id.at<std::int32_t>(y, x) != static_cast<int>(o + 1)) continue;  // hidden behind another
    EXPECT_EQ(out.labels.at<std::uint8_t>(y, x), labels::kRock);
    ++rocks_checked;
  }
  EXPECT_GT(rocks_checked, 0);
  // A camera looking at the horizon sees sky in its top rows and sand in its bottom rows.
  const Pose T_level = lookAt(Eigen::Vector3d(0, -1, 1.0), Eigen::Vector3d(0, 5, 1.0));
  const auto level = v.renderer.render(v.rig.left(), T_level, *Lighting::lab("all"), {});
  EXPECT_EQ(level.labels.at<std::uint8_t>(2, level.labels.cols / 2), labels::kSky);
  EXPECT_TRUE(std::isinf(level.depth.at<float>(2, level.labels.cols / 2)));
  EXPECT_EQ(level.labels.at<std::uint8_t>(level.labels.rows - 3, level.labels.cols / 2), labels::kSand);
}

TEST(Renderer, SameSeedGivesIdenticalImages) {
  View a(depot(4)), b(depot(4));
  RenderOptions opt;
  opt.noise_seed = 11;
  const auto ia = a.renderer.renderStereo(a.rig, a.T_map_cam, *Lighting::lab("west"), opt);
  const auto ib = b.renderer.renderStereo(b.rig, b.T_map_cam, *Lighting::lab("west"), opt);
  EXPECT_EQ(cv::norm(ia.left.image, ib.left.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(ia.right.image, ib.right.image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(ia.left.labels, ib.left.labels, cv::NORM_INF), 0.0);
  opt.noise_seed = 12;
  const auto ic = a.renderer.render(a.rig.left(), a.T_map_cam, *Lighting::lab("west"), opt);
  EXPECT_GT(cv::norm(ia.left.image, ic.image, cv::NORM_INF), 0.0);  // other noise
}

TEST(Renderer, StereoPairsAreRectified) {
  // SIFT matches between left and right agree in their rows and their disparity gives the depth.
  View v(depot(), 0.25);
  const auto pair = v.renderer.renderStereo(v.rig, v.T_map_cam, *Lighting::lab("all"), {});
  auto sift = cv::SIFT::create();
  std::vector<cv::KeyPoint> kl, kr;
  cv::Mat dl, dr;
  sift->detectAndCompute(pair.left.image, cv::noArray(), kl, dl);
  sift->detectAndCompute(pair.right.image, cv::noArray(), kr, dr);
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_L2).knnMatch(dl, dr, knn, 2);
  std::vector<double> dv, depth_error;
  for (const auto& m : knn) {
    if (m.size() < 2 || m[0].distance > 0.6 * m[1].distance) continue;
    const cv::Point2f a = kl[m[0].queryIdx].pt, b = kr[m[0].trainIdx].pt;
    dv.push_back(std::abs(a.y - b.y));
    const float z = pair.left.depth.at<float>(static_cast<int>(std::lround(a.y)), static_cast<int>(std::lround(a.x)));
    if (std::isfinite(z) && a.x - b.x > 1) depth_error.push_back(std::abs(v.rig.depthFromDisparity(a.x - b.x) - z) / z);
  }
  ASSERT_GT(dv.size(), 30u);
  std::nth_element(dv.begin(), dv.begin() + dv.size() / 2, dv.end());
  EXPECT_LT(dv[dv.size() / 2], 0.5);
  std::nth_element(depth_error.begin(), depth_error.begin() + depth_error.size() / 2, depth_error.end());
  EXPECT_LT(depth_error[depth_error.size() / 2], 0.02);
}

TEST(Renderer, RockShadowFallsAwayFromTheSun) {
  // One rock on flat sand, seen from straight above, lit from the east 25 degrees above the horizon:
  // the sand just west of the rock is in shadow, the sand just east is not.
  SceneConfig cfg;
  cfg.size_x_m = 2.0, cfg.size_y_m = 2.0, cfg.resolution_m = 0.01;
  cfg.dune_amplitude_m = cfg.ripple_amplitude_m = cfg.roughness_m = 0;
  cfg.rocks_per_m2 = cfg.pebbles_per_m2 = cfg.cluster_rocks_per_m2 = 0;
  cfg.tube = false;
  Scene scene = generateScene(cfg);
  SceneConfig with_rock = cfg;
  with_rock.rock_min_diameter_m = with_rock.rock_max_diameter_m = 0.3;
  with_rock.rocks_per_m2 = 0.25;  // one rock on 4 m^2
  scene = generateScene(with_rock);
  ASSERT_EQ(scene.objects.size(), 1u);
  const Eigen::Vector3d c = scene.objects[0].T_map_object.translation();
  Renderer renderer(scene);
  const PinholeCamera cam(400, 400, 199.5, 199.5, 400, 400);
  const Pose T =
      lookAt(Eigen::Vector3d(c.x(), c.y(), 2.0), Eigen::Vector3d(c.x(), c.y(), 0.0), Eigen::Vector3d::UnitY());
  RenderOptions opt;
  opt.colour = false;
  const auto img = renderer.render(cam, T, Lighting::sun(90.0, 25.0), opt);
  auto mean_at = [&](double dx) {
    double sum = 0;
    int n = 0;
    for (double dy = -0.05; dy <= 0.05; dy += 0.01) {
      const auto px = cam.project(T.inverse() * Eigen::Vector3d(c.x() + dx, c.y() + dy, 0.0));
      const int x = static_cast<int>(std::lround(px->x())), y = static_cast<int>(std::lround(px->y()));
      if (img.object_id.at<std::int32_t>(y, x) != 0) continue;
      sum += img.image.at<std::uint8_t>(y, x);
      ++n;
    }
    return n ? sum / n : -1.0;
  };
  const double west = mean_at(-0.25), east = mean_at(0.25);
  ASSERT_GT(west, -1);
  ASSERT_GT(east, -1);
  std::cout << "sand brightness 25 cm west of the rock " << west << ", east " << east << " (sun in the east)\n";
  EXPECT_LT(west, 0.5 * east) << "west " << west << " east " << east;
  // And the shadow flips with the sun.
  const auto img2 = renderer.render(cam, T, Lighting::sun(270.0, 25.0), opt);
  const auto px = cam.project(T.inverse() * Eigen::Vector3d(c.x() + 0.25, c.y(), 0.0));
  const auto px2 = cam.project(T.inverse() * Eigen::Vector3d(c.x() - 0.25, c.y(), 0.0));
  EXPECT_LT(img2.image.at<std::uint8_t>(static_cast<int>(px->y()), static_cast<int>(px->x())),
            0.5 * img2.image.at<std::uint8_t>(static_cast<int>(px2->y()), static_cast<int>(px2->x())));
}

TEST(Renderer, DriftsBuryTheTube) {
  auto tube_pixels = [](double drift_m) {
    SceneConfig cfg = depot();
    cfg.tube_drift_m = drift_m;
    View v(cfg, 0.25);
    const auto out = v.renderer.render(v.rig.left(), v.T_map_cam, *Lighting::lab("all"), {});
    return cv::countNonZero(out.labels == labels::kTube);
  };
  const int clear = tube_pixels(0.0), partly = tube_pixels(0.009), buried = tube_pixels(0.03);
  std::cout << "tube pixels: clear " << clear << ", drift 9 mm " << partly << ", drift 30 mm " << buried << "\n";
  EXPECT_GT(clear, 300);
  EXPECT_GT(partly, 0);
  EXPECT_LT(partly, 0.8 * clear);
  EXPECT_EQ(buried, 0);
}

TEST(Renderer, RocksCarryMoreFeaturesThanSand) {
  // Features per pixel on rock against sand, SIFT and AKAZE, as in real imagery.
  View v(depot(), 0.5);
  RenderOptions opt;
  opt.colour = false;
  const auto out = v.renderer.render(v.rig.left(), v.T_map_cam, *Lighting::lab("all"), opt);
  const cv::Mat rock = out.labels == labels::kRock, sand = out.labels == labels::kSand;
  cv::Mat rock_inner, sand_inner;  // away from the rock outlines, whose contrast is not texture
  cv::erode(rock, rock_inner, cv::Mat(), cv::Point(-1, -1), 4);
  cv::erode(sand, sand_inner, cv::Mat(), cv::Point(-1, -1), 4);
  cv::Mat rock_far;
  cv::dilate(rock, rock_far, cv::Mat(), cv::Point(-1, -1), 6);
  sand_inner &= ~rock_far;
  ASSERT_GT(cv::countNonZero(rock_inner), 2000);
  for (const cv::Ptr<cv::Feature2D>& detector :
       std::vector<cv::Ptr<cv::Feature2D>>{cv::SIFT::create(), cv::AKAZE::create()}) {
    std::vector<cv::KeyPoint> kp;
    detector->detect(out.image, kp);
    int on_rock = 0, on_sand = 0;
    for (const auto& k : kp) {
      const int x = static_cast<int>(k.pt.x), y = static_cast<int>(k.pt.y);
      on_rock += rock_inner.at<std::uint8_t>(y, x) != 0;
      on_sand += sand_inner.at<std::uint8_t>(y, x) != 0;
    }
    const double rock_density = on_rock / static_cast<double>(cv::countNonZero(rock_inner));
    const double sand_density = on_sand / static_cast<double>(cv::countNonZero(sand_inner));
    std::cout << detector->getDefaultName() << ": " << rock_density * 1e4 << " features per 10^4 rock pixels, "
              << sand_density * 1e4 << " per 10^4 sand pixels\n";
    EXPECT_GT(on_rock, 20) << detector->getDefaultName();
    EXPECT_GT(rock_density, 3.0 * sand_density)
        << detector->getDefaultName() << ": rock " << rock_density << " sand " << sand_density;
  }
}
