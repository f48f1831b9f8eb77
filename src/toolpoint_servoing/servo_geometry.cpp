#include "planetary_perception/toolpoint_servoing/servo_geometry.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <vector>

namespace planetary_perception::toolpoint {

namespace {

/// Optical axes further apart than this are not "looking at the same surface" [cos 60 deg].
constexpr double kMinAxisCosine = 0.5;
constexpr int kMinCropPx = 32;

Eigen::Vector2d centre(int width, int height) { return {0.5 * (width - 1), 0.5 * (height - 1)}; }

Eigen::Vector2d toEigen(const cv::Point2d& p) { return {p.x, p.y}; }
cv::Point2d toCv(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }

Similarity translation(double tx, double ty) {
  Similarity s;
  s.tx = tx;
  s.ty = ty;
  return s;
}

/// The point of the plane z = plane_z (world) seen at a pixel; empty when the ray misses it.
std::optional<Eigen::Vector3d> surfacePoint(const Pose& T_world_cam, const PinholeCamera& cam,
                                            const Eigen::Vector2d& px, double plane_z) {
  const Eigen::Vector3d dir = T_world_cam.linear() * cam.unproject(px);
  const Eigen::Vector3d origin = T_world_cam.translation();
  if (std::abs(dir.z()) < 1e-12) return std::nullopt;
  const double lambda = (plane_z - origin.z()) / dir.z();
  if (!(lambda > 0)) return std::nullopt;
  return origin + lambda * dir;
}

}  // namespace

bool PixelRect::inside(int image_width, int image_height) const {
  return !empty() && x >= 0 && y >= 0 && x + width <= image_width && y + height <= image_height;
}

PixelRect footprintRoi(const Eigen::Vector2d& target_px, const PinholeCamera& context, double context_distance_m,
                       const PinholeCamera& tool, double standoff_m) {
  const double k = (context.fx() / context_distance_m) / (tool.fx() / standoff_m);
  PixelRect r;
  r.width = std::max(1, static_cast<int>(std::lround(tool.width() * k)));
  r.height = std::max(1, static_cast<int>(std::lround(tool.height() * k)));
  // The ROI's area spans [x - 0.5, x + width - 0.5]: its centre is x - 0.5 + width / 2.
  r.x = static_cast<int>(std::lround(target_px.x() + 0.5 - 0.5 * r.width));
  r.y = static_cast<int>(std::lround(target_px.y() + 0.5 - 0.5 * r.height));
  return r;
}

Similarity targetViewToContext(const PixelRect& roi, int tool_width, int tool_height) {
  Similarity s;
  s.scale = std::sqrt((static_cast<double>(roi.width) / tool_width) * (static_cast<double>(roi.height) / tool_height));
  const Eigen::Vector2d roi_centre(roi.x - 0.5 + 0.5 * roi.width, roi.y - 0.5 + 0.5 * roi.height);
  const Eigen::Vector2d t = roi_centre - s.scale * centre(tool_width, tool_height);
  s.tx = t.x();
  s.ty = t.y();
  return s;
}

Result<ViewGeometry> viewGeometry(const Pose& T_context_tool, const PinholeCamera& context, double context_distance_m,
                                  const PinholeCamera& tool) {
  using R = Result<ViewGeometry>;
  const Eigen::Vector3d c = T_context_tool.translation();
  const Eigen::Vector3d axis = T_context_tool.linear().col(2);
  if (axis.z() < kMinAxisCosine) {
    std::ostringstream s;
    s << "the toolpoint camera's optical axis is " << std::acos(std::clamp(axis.z(), -1.0, 1.0)) * 180.0 / M_PI
      << " deg off the context camera's (at most 60): it does not look at the surface the context camera sees";
    return R::failure(s.str());
  }
  ViewGeometry g;
  g.tool_distance_m = (context_distance_m - c.z()) / axis.z();
  if (!(g.tool_distance_m > 0)) {
    std::ostringstream s;
    s << "the surface (" << context_distance_m << " m in front of the context camera) is " << -g.tool_distance_m
      << " m behind the toolpoint camera";
    return R::failure(s.str());
  }
  const Eigen::Vector3d x_axis = T_context_tool.linear().col(0);
  g.relative_roll_rad = std::atan2(x_axis.y(), x_axis.x());
  // The point the toolpoint's principal ray meets on the surface, in the context image.
  const auto seen = context.project(c + g.tool_distance_m * axis);
  if (!seen) return R::failure("the surface point under the toolpoint camera is behind the context camera");
  Similarity s;
  s.scale = (context.fx() / context_distance_m) / (tool.fx() / g.tool_distance_m);
  s.rotation_rad = g.relative_roll_rad;
  const Eigen::Vector2d mapped = toEigen(s.apply(cv::Point2d(tool.cx(), tool.cy())));
  s.tx = seen->x() - mapped.x();
  s.ty = seen->y() - mapped.y();
  g.tool_to_context = s;
  return R::success(g);
}

Result<PixelRect> referenceCrop(const PixelRect& roi, const Similarity& tool_to_context, int tool_width,
                                int tool_height, double margin, int context_width, int context_height) {
  double u0 = roi.x - 0.5, v0 = roi.y - 0.5, u1 = roi.x + roi.width - 0.5, v1 = roi.y + roi.height - 0.5;
  for (const cv::Point2d corner :
       {cv::Point2d(-0.5, -0.5), cv::Point2d(tool_width - 0.5, -0.5), cv::Point2d(tool_width - 0.5, tool_height - 0.5),
        cv::Point2d(-0.5, tool_height - 0.5)}) {
    const cv::Point2d p = tool_to_context.apply(corner);
    u0 = std::min(u0, p.x), v0 = std::min(v0, p.y), u1 = std::max(u1, p.x), v1 = std::max(v1, p.y);
  }
  const double grow_u = margin * (u1 - u0), grow_v = margin * (v1 - v0);
  const int x0 = std::max(0, static_cast<int>(std::floor(u0 - grow_u + 0.5)));
  const int y0 = std::max(0, static_cast<int>(std::floor(v0 - grow_v + 0.5)));
  const int x1 = std::min(context_width, static_cast<int>(std::ceil(u1 + grow_u + 0.5)));
  const int y1 = std::min(context_height, static_cast<int>(std::ceil(v1 + grow_v + 0.5)));
  if (x1 - x0 < kMinCropPx || y1 - y0 < kMinCropPx) {
    std::ostringstream s;
    s << "the target region and the toolpoint camera's predicted view leave " << std::max(0, x1 - x0) << " x "
      << std::max(0, y1 - y0) << " px of the " << context_width << " x " << context_height
      << " context image to register onto (at least " << kMinCropPx << " x " << kMinCropPx << ")";
    return Result<PixelRect>::failure(s.str());
  }
  return Result<PixelRect>::success(PixelRect{x0, y0, x1 - x0, y1 - y0});
}

RegistrationPrior toCropPrior(RegistrationPrior prior, const PixelRect& crop) {
  prior.query_to_reference = translation(-crop.x, -crop.y).compose(prior.query_to_reference);
  return prior;
}

Registration toFullReference(Registration registration, const PixelRect& crop) {
  registration.query_to_reference = translation(crop.x, crop.y).compose(registration.query_to_reference);
  for (Correspondence& c : registration.inlier_matches) c.reference += cv::Point2f(crop.x, crop.y);
  return registration;
}

Result<TrueTargetError> trueTargetError(const Pose& T_world_context, const PinholeCamera& context,
                                        const Pose& T_world_tool, const PinholeCamera& tool, const PixelRect& roi,
                                        double surface_z_m) {
  using R = Result<TrueTargetError>;
  const int w = tool.width(), h = tool.height();
  const Similarity desired = targetViewToContext(roi, w, h);
  const Pose T_tool_world = T_world_tool.inverse();
  const std::vector<Eigen::Vector2d> target{{0, 0}, {w - 1.0, 0}, {w - 1.0, h - 1.0}, {0, h - 1.0}};
  TrueTargetError e;
  std::vector<Eigen::Vector2d> current;
  for (const Eigen::Vector2d& t : target) {
    const auto X = surfacePoint(T_world_context, context, toEigen(desired.apply(toCv(t))), surface_z_m);
    if (!X) return R::failure("a corner of the target region does not see the surface from the context camera");
    const auto p = tool.project(T_tool_world * *X);
    if (!p) return R::failure("a corner of the target region is behind the toolpoint camera");
    current.push_back(*p);
    e.corner_px = std::max(e.corner_px, (*p - t).norm());
  }
  // Least-squares similarity current -> target: [a -b; b a] about the centroids.
  Eigen::Vector2d mc = Eigen::Vector2d::Zero(), mt = Eigen::Vector2d::Zero();
  const double count = static_cast<double>(target.size());
  for (std::size_t k = 0; k < target.size(); ++k) mc += current[k] / count, mt += target[k] / count;
  double a = 0, b = 0, n = 0;
  for (std::size_t k = 0; k < target.size(); ++k) {
    const Eigen::Vector2d c = current[k] - mc, t = target[k] - mt;
    a += c.dot(t), b += c.x() * t.y() - c.y() * t.x(), n += c.squaredNorm();
  }
  e.scale_error = std::hypot(a, b) / n - 1.0;
  e.rotation_rad = std::atan2(b, a);
  const auto roi_point =
      surfacePoint(T_world_context, context, toEigen(desired.apply(toCv(centre(w, h)))), surface_z_m);
  const auto view_point = surfacePoint(T_world_tool, tool, centre(w, h), surface_z_m);
  if (!roi_point || !view_point) return R::failure("the toolpoint camera does not see the surface");
  e.centre_m = (*roi_point - *view_point).norm();
  const Eigen::Vector3d axis = T_world_tool.linear().col(2);
  e.distance_m = std::abs(axis.z()) > 1e-12 ? (surface_z_m - T_world_tool.translation().z()) / axis.z() : 0.0;
  return R::success(e);
}

}  // namespace planetary_perception::toolpoint
