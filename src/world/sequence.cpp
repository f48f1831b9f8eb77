#include "planetary_perception/world/sequence.h"

#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/progress.h"
#include "planetary_perception/world/noise.h"
#include "planetary_perception/world/rigs.h"

namespace planetary_perception::world {

namespace fs = std::filesystem;

namespace {

constexpr double kDeg = M_PI / 180.0;

// The rover standing at xy with heading yaw, its attitude set by the sand under its wheels (a
// 1 m x 0.8 m wheelbase), not by the ripples under its centre.
Pose basePose(const Scene& scene, const Eigen::Vector2d& xy, double yaw) {
  const Eigen::Vector2d f(std::cos(yaw), std::sin(yaw)), l(-f.y(), f.x());
  auto h = [&](const Eigen::Vector2d& p) { return scene.ground.height(p.x(), p.y()); };
  const double dz_forward = h(xy + 0.5 * f) - h(xy - 0.5 * f), dz_left = h(xy + 0.4 * l) - h(xy - 0.4 * l);
  const Eigen::Vector3d along = Eigen::Vector3d(f.x(), f.y(), dz_forward / 1.0).normalized();
  const Eigen::Vector3d across = Eigen::Vector3d(l.x(), l.y(), dz_left / 0.8).normalized();
  const Eigen::Vector3d z = along.cross(across).normalized();
  const Eigen::Vector3d forward(f.x(), f.y(), 0.0);
  const Eigen::Vector3d x = (forward - forward.dot(z) * z).normalized();
  Eigen::Matrix3d R;
  R << x, z.cross(x), z;
  return makePose(R, Eigen::Vector3d(xy.x(), xy.y(), scene.ground.height(xy.x(), xy.y())));
}

}  // namespace

std::string SequenceConfig::problem() const {
  if (!rigSpec(rig)) return rigSpec(rig).error();
  if (!(scale > 0.05 && scale <= 4)) return "scale must be in (0.05, 4]";
  if (!(rate_hz > 0 && rate_hz <= 100)) return "rate_hz must be in (0, 100]";
  if (!(speed_m_s > 0 && speed_m_s < 10)) return "speed_m_s must be in (0, 10)";
  if (!(loop_radius_x_m > 0.5 && loop_radius_y_m > 0.5)) return "loop radii must exceed 0.5 m";
  if (!(mast_height_m > 0.1 && mast_height_m < 10)) return "mast_height_m must be in (0.1, 10)";
  if (!(tilt_deg > -89 && tilt_deg < 89)) return "tilt_deg must be in (-89, 89)";
  if (pan_every_m < 0) return "pan_every_m must be zero or positive";
  if (!(pan_rate_deg_s > 0) || pan_amplitude_deg < 0 || pan_amplitude_deg > 180)
    return "pan_rate_deg_s must be positive and pan_amplitude_deg in [0, 180]";
  if (max_frames < 0) return "max_frames must be zero or positive";
  return "";
}

Result<std::vector<SequenceFrame>> planSequence(const Scene& scene, const SequenceConfig& cfg) {
  using R = Result<std::vector<SequenceFrame>>;
  if (const std::string p = cfg.problem(); !p.empty()) return R::failure("sequence: " + p);
  const Heightfield& g = scene.ground;
  const Eigen::Vector2d centre(0.5 * (g.x0_m + g.xMax()), 0.5 * (g.y0_m + g.yMax()));
  const double margin = 1.0;
  if (centre.x() - cfg.loop_radius_x_m - margin < g.x0_m || centre.x() + cfg.loop_radius_x_m + margin > g.xMax() ||
      centre.y() - cfg.loop_radius_y_m - margin < g.y0_m || centre.y() + cfg.loop_radius_y_m + margin > g.yMax())
    return R::failure("sequence: the loop (radii " + std::to_string(cfg.loop_radius_x_m) + " x " +
                      std::to_string(cfg.loop_radius_y_m) + " m) does not fit in the terrain with 1 m to spare");

  const RigSpec spec = *rigSpec(cfg.rig);
  const Pose T_mast_left =
      makePose(poseFromXyzRpy(Eigen::Vector3d::Zero(), Eigen::Vector3d(-M_PI / 2, 0, -M_PI / 2)).linear(),
               Eigen::Vector3d(0, spec.baseline_m / 2, 0));
  auto mast = [&](double pan_deg) {
    return makePose((Eigen::AngleAxisd(pan_deg * kDeg, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(cfg.tilt_deg * kDeg, Eigen::Vector3d::UnitY()))
                        .toRotationMatrix(),
                    Eigen::Vector3d(0, 0, cfg.mast_height_m));
  };
  auto at = [&](double t) -> Eigen::Vector2d {
    return centre + Eigen::Vector2d(cfg.loop_radius_x_m * std::cos(t), cfg.loop_radius_y_m * std::sin(t));
  };
  // Walk the ellipse by arc length: one frame every speed / rate metres; a pan every pan_every_m.
  std::vector<SequenceFrame> frames;
  const double dt_s = 1.0 / cfg.rate_hz, step_m = cfg.speed_m_s * dt_s;
  auto add = [&](const Eigen::Vector2d& xy, double yaw, double pan) {
    const std::int64_t stamp = cfg.start_stamp_ns + static_cast<std::int64_t>(std::llround(frames.size() * dt_s * 1e9));
    frames.push_back({stamp, basePose(scene, xy, yaw), mast(pan), T_mast_left, pan});
  };
  double t = 0, travelled = 0, next_pan = cfg.pan_every_m > 0 ? cfg.pan_every_m : 1e300;
  const double dt_param = 1e-4;
  while (t < 2 * M_PI) {
    const Eigen::Vector2d xy = at(t), ahead = at(t + dt_param);
    const double yaw = std::atan2(ahead.y() - xy.y(), ahead.x() - xy.x());
    add(xy, yaw, 0.0);
    if (travelled >= next_pan) {
      // Pan 0 -> +A -> -A -> 0 at pan_rate, standing still.
      const double step_deg = cfg.pan_rate_deg_s * dt_s, A = cfg.pan_amplitude_deg;
      for (double p = step_deg; p < A; p += step_deg) add(xy, yaw, p);
      for (double p = A; p > -A; p -= step_deg) add(xy, yaw, p);
      for (double p = -A; p < 0; p += step_deg) add(xy, yaw, p);
      next_pan += cfg.pan_every_m;
    }
    // Advance the parameter by one step of arc length.
    const double speed_param = (ahead - xy).norm() / dt_param;
    t += step_m / speed_param;
    travelled += step_m;
    if (cfg.max_frames > 0 && static_cast<int>(frames.size()) >= cfg.max_frames) break;
  }
  if (cfg.max_frames > 0 && static_cast<int>(frames.size()) > cfg.max_frames) frames.resize(cfg.max_frames);
  return R::success(std::move(frames));
}

Status renderSequence(const Renderer& renderer, const StereoCamera& rig, const SequenceConfig& cfg,
                      const std::vector<SequenceFrame>& frames, int jobs,
                      const std::function<Status(std::size_t, const SequenceFrame&, const Renderer::StereoPair&)>& sink,
                      bool show_progress) {
  const RigSpec spec = *rigSpec(cfg.rig);
  const Lighting lighting = Lighting::sun(cfg.sun_azimuth_deg, cfg.sun_elevation_deg);
  std::mutex m;
  std::condition_variable cv;
  std::map<std::size_t, Renderer::StereoPair> ready;
  std::size_t next_render = 0, next_sink = 0;
  bool stop = false;
  const std::size_t window = 2 * static_cast<std::size_t>(std::max(jobs, 1));
  auto worker = [&] {
    for (;;) {
      std::size_t i;
      {
        std::unique_lock<std::mutex> lock(m);
        cv.wait(lock, [&] { return stop || next_render >= frames.size() || next_render < next_sink + window; });
        if (stop || next_render >= frames.size()) return;
        i = next_render++;
      }
      RenderOptions opt;
      opt.colour = spec.colour;
      // Fixed exposure over the sequence, as a real camera would keep between frames of one scene.
      opt.auto_exposure = false;
      opt.exposure = 1.1;
      opt.noise_seed = mix64(cfg.seed * 1000003 + i);
      Renderer::StereoPair pair = renderer.renderStereo(rig, frames[i].T_map_left(), lighting, opt);
      std::lock_guard<std::mutex> lock(m);
      ready.emplace(i, std::move(pair));
      cv.notify_all();
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < std::max(jobs, 1); ++j) threads.emplace_back(worker);
  Progress progress(frames.size(), "stereo frames", show_progress);
  Status status = okStatus();
  while (next_sink < frames.size()) {
    Renderer::StereoPair pair;
    {
      std::unique_lock<std::mutex> lock(m);
      cv.wait(lock, [&] { return ready.count(next_sink) > 0; });
      pair = std::move(ready.at(next_sink));
      ready.erase(next_sink);
    }
    status = sink(next_sink, frames[next_sink], pair);
    progress.advance();
    std::lock_guard<std::mutex> lock(m);
    ++next_sink;
    if (!status) stop = true;
    cv.notify_all();
    if (stop) break;
  }
  {
    std::lock_guard<std::mutex> lock(m);
    stop = true;
  }
  cv.notify_all();
  for (auto& t : threads) t.join();
  progress.finish();
  return status;
}

// ---- EuRoC ------------------------------------------------------------------------------------

namespace {

std::string matrixData(const Eigen::Matrix4d& T) {
  std::ostringstream s;
  s.precision(17);
  for (int i = 0; i < 16; ++i) s << (i ? ", " : "") << T(i / 4, i % 4);
  return s.str();
}

Status writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!out || !(out << text) || !out.flush()) return Status::failure(path + ": cannot write");
  return okStatus();
}

std::string tumLine(std::int64_t stamp_ns, const Pose& T) {
  const Eigen::Quaterniond q(T.linear());
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", stamp_ns * 1e-9, T.translation().x(),
                T.translation().y(), T.translation().z(), q.x(), q.y(), q.z(), q.w());
  return buf;
}

}  // namespace

Result<EurocWriter> EurocWriter::create(const std::string& folder, const StereoCamera& rig, const SequenceConfig& cfg,
                                        const Pose& T_mast_left) {
  using R = Result<EurocWriter>;
  EurocWriter w;
  w.folder_ = folder;
  std::error_code ec;
  for (const char* dir : {"mav0/cam0/data", "mav0/cam1/data", "mav0/state_groundtruth_estimate0"}) {
    fs::create_directories(fs::path(folder) / dir, ec);
    if (ec) return R::failure(folder + "/" + dir + ": cannot create: " + ec.message());
  }
  const Pose T_left_right = makePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(rig.baseline(), 0, 0));
  for (int cam = 0; cam < 2; ++cam) {
    const Pose T_BS = cam == 0 ? T_mast_left : T_mast_left * T_left_right;
    const PinholeCamera c = cam == 0 ? rig.left() : rig.right();
    std::ostringstream y;
    y.precision(17);
    y << "%YAML:1.0\n# Synthetic: planetary_perception world, rectified pinhole, no distortion.\n"
      << "sensor_type: camera\ncomment: " << cfg.rig << " cam" << cam << " (synthetic)\n\n"
      << "# Sensor extrinsics wrt. the body-frame (mast_link).\nT_BS:\n  cols: 4\n  rows: 4\n  data: ["
      << matrixData(T_BS.matrix()) << "]\n\nrate_hz: " << cfg.rate_hz << "\nresolution: [" << c.width() << ", "
      << c.height() << "]\ncamera_model: pinhole\nintrinsics: [" << c.fx() << ", " << c.fy() << ", " << c.cx() << ", "
      << c.cy() << "] #fu, fv, cu, cv\ndistortion_model: radial-tangential\n"
      << "distortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n";
    if (auto s = writeFile(folder + "/mav0/cam" + std::to_string(cam) + "/sensor.yaml", y.str()); !s)
      return R::failure(s.error());
    w.cam_csv_[cam] = "#timestamp [ns],filename\n";
  }
  w.gt_csv_ = "#time(ns),px,py,pz,qw,qx,qy,qz,vx,vy,vz,bwx,bwy,bwz,bax,bay,baz\n";
  w.tum_ = "# timestamp(s) tx ty tz qx qy qz qw  (left camera optical frame in map)\n";
  w.base_csv_ = "# timestamp(s) tx ty tz qx qy qz qw  (base_link in map)\n";
  return R::success(std::move(w));
}

Status EurocWriter::write(const SequenceFrame& f, const Renderer::StereoPair& pair) {
  const std::string name = std::to_string(f.stamp_ns) + ".png";
  for (int cam = 0; cam < 2; ++cam) {
    const std::string path = folder_ + "/mav0/cam" + std::to_string(cam) + "/data/" + name;
    if (!cv::imwrite(path, cam == 0 ? pair.left.image : pair.right.image))
      return Status::failure(path + ": cannot write");
    cam_csv_[cam] += std::to_string(f.stamp_ns) + "," + name + "\n";
  }
  const Pose T_map_mast = f.T_map_base * f.T_base_mast;
  const Eigen::Quaterniond q(T_map_mast.linear());
  char buf[512];
  std::snprintf(buf, sizeof buf, "%lld,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,%.9f,0,0,0,0,0,0,0,0,0\n",
                static_cast<long long>(f.stamp_ns), T_map_mast.translation().x(), T_map_mast.translation().y(),
                T_map_mast.translation().z(), q.w(), q.x(), q.y(), q.z());
  gt_csv_ += buf;
  tum_ += tumLine(f.stamp_ns, f.T_map_left());
  base_csv_ += tumLine(f.stamp_ns, f.T_map_base);
  return okStatus();
}

Status EurocWriter::close() {
  for (int cam = 0; cam < 2; ++cam)
    if (auto s = writeFile(folder_ + "/mav0/cam" + std::to_string(cam) + "/data.csv", cam_csv_[cam]); !s) return s;
  if (auto s = writeFile(folder_ + "/mav0/state_groundtruth_estimate0/data.csv", gt_csv_); !s) return s;
  if (auto s = writeFile(folder_ + "/groundtruth_tum.txt", tum_); !s) return s;
  return writeFile(folder_ + "/base_link_tum.txt", base_csv_);
}

}  // namespace planetary_perception::world
