#include "planetary_perception/world/closeup.h"

#include <cmath>

#include "planetary_perception/world/noise.h"

namespace planetary_perception::world {

namespace {

PinholeCamera pinhole(double hfov_deg, int w, int h) {
  const double f = 0.5 * w / std::tan(0.5 * hfov_deg * M_PI / 180.0);
  return PinholeCamera(f, f, 0.5 * (w - 1), 0.5 * (h - 1), w, h);
}

// Looking straight down from height d above (x, y), image x along map +x rotated by roll.
Pose downLooking(double x, double y, double d, double roll_rad) {
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // optical z = -map z, optical y (down in the image) = -map y
  R = R * Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return makePose(R, Eigen::Vector3d(x, y, d));
}

// The homography of the plane z = z0 from one camera's pixels to another's.
Eigen::Matrix3d planeHomography(const PinholeCamera& from, const Pose& T_map_from, const PinholeCamera& to,
                                const Pose& T_map_to, double z0) {
  // Plane points (X, Y, z0, 1) -> pixels: K [R | t] applied to (X, Y, z0) = K (R_cols(0,1) * (X, Y) + R_col2 * z0 + t).
  auto planeToPixel = [z0](const PinholeCamera& c, const Pose& T_map_cam) {
    const Pose T = T_map_cam.inverse();
    Eigen::Matrix3d M;
    M << T.linear().col(0), T.linear().col(1), T.linear().col(2) * z0 + T.translation();
    return Eigen::Matrix3d(c.K() * M);
  };
  return planeToPixel(to, T_map_to) * planeToPixel(from, T_map_from).inverse();
}

}  // namespace

std::string CloseupConfig::problem() const {
  if (!(context_distance_m > 0.05) || !(target_distance_m > 0.05)) return "distances must exceed 5 cm";
  if (!(context_hfov_deg > 1 && context_hfov_deg < 120 && target_hfov_deg > 1 && target_hfov_deg < 120))
    return "fields of view must be in (1, 120) deg";
  if (context_width < 16 || context_height < 16 || target_width < 16 || target_height < 16)
    return "images must be at least 16 x 16";
  if (!(relief_m >= 0 && relief_m < 0.05)) return "relief_m must be in [0, 0.05)";
  return "";
}

Result<CloseupPair> renderCloseup(const CloseupConfig& cfg) {
  if (const std::string p = cfg.problem(); !p.empty()) return Result<CloseupPair>::failure("close-up: " + p);
  // A bedrock patch large enough for the context view, with millimetre relief.
  SceneConfig sc;
  sc.seed = cfg.seed;
  sc.ground = "rock";
  const double half_width = cfg.context_distance_m * std::tan(0.5 * cfg.context_hfov_deg * M_PI / 180.0);
  sc.size_x_m = sc.size_y_m = std::max(0.5, 2.4 * half_width);
  sc.resolution_m = 0.001;
  sc.dune_amplitude_m = cfg.relief_m;
  sc.dune_wavelength_m = 0.08;
  sc.ripple_amplitude_m = 0.0;
  sc.roughness_m = 0.25 * cfg.relief_m;
  sc.rocks_per_m2 = sc.pebbles_per_m2 = sc.cluster_rocks_per_m2 = 0.0;
  sc.tube = false;
  const Scene scene = generateScene(sc);
  Renderer renderer(scene);

  CloseupPair out{cv::Mat(),
                  cv::Mat(),
                  pinhole(cfg.context_hfov_deg, cfg.context_width, cfg.context_height),
                  pinhole(cfg.target_hfov_deg, cfg.target_width, cfg.target_height),
                  Pose::Identity(),
                  Pose::Identity(),
                  1.0,
                  0.0,
                  0.0,
                  0.0,
                  Eigen::Matrix<double, 2, 3>::Zero(),
                  0.0};
  out.T_map_context = downLooking(0, 0, cfg.context_distance_m, 0.0);
  out.T_map_target = downLooking(cfg.target_offset_x_m, cfg.target_offset_y_m, cfg.target_distance_m,
                                 -cfg.target_rotation_deg * M_PI / 180);
  RenderOptions context_opt;
  context_opt.noise_seed = mix64(cfg.seed + 1);
  out.context = renderer
                    .render(out.context_camera, out.T_map_context,
                            Lighting::sun(cfg.context_sun_azimuth_deg, cfg.context_sun_elevation_deg), context_opt)
                    .image;
  RenderOptions target_opt;
  target_opt.colour = false;
  target_opt.modality = cfg.target_modality;
  target_opt.noise_seed = mix64(cfg.seed + 2);
  const RenderedImage target =
      renderer.render(out.target_camera, out.T_map_target,
                      Lighting::sun(cfg.target_sun_azimuth_deg, cfg.target_sun_elevation_deg), target_opt);
  out.target = target.image;

  // The similarity of the mean plane (z = 0), and how far the real surface strays from it.
  const Eigen::Matrix3d H =
      planeHomography(out.context_camera, out.T_map_context, out.target_camera, out.T_map_target, 0.0);
  const Eigen::Matrix3d A = H / H(2, 2);
  out.A_target_context = A.topRows<2>();
  out.scale = std::sqrt(std::abs(A.topLeftCorner<2, 2>().determinant()));
  out.rotation_rad = std::atan2(A(1, 0), A(0, 0));
  out.tx_px = A(0, 2);
  out.ty_px = A(1, 2);
  const Eigen::Matrix3d H_inv = A.inverse();
  const Pose T_context_target = out.T_map_context.inverse() * out.T_map_target;
  for (int y = 0; y < target.depth.rows; y += 4)
    for (int x = 0; x < target.depth.cols; x += 4) {
      const float z = target.depth.at<float>(y, x);
      if (!std::isfinite(z)) continue;
      const auto px = out.context_camera.project(T_context_target * out.target_camera.unproject({x, y}, z));
      if (!px) continue;
      const Eigen::Vector3d h = H_inv * Eigen::Vector3d(x, y, 1);
      out.max_parallax_px = std::max(out.max_parallax_px, (*px - h.hnormalized()).norm() * out.scale);
    }
  return Result<CloseupPair>::success(std::move(out));
}

}  // namespace planetary_perception::world
