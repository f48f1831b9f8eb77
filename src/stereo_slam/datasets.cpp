#include "planetary_perception/stereo_slam/datasets.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include <yaml-cpp/yaml.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/stereo_slam/rectification.h"

namespace planetary_perception::stereo_slam {

namespace fs = std::filesystem;

namespace {

struct FramePaths {
  std::int64_t stamp_ns;
  std::string left, right;
};

// Both layouts: images read on demand, remapped when the pair needs rectifying.
class FolderDataset : public StereoDataset {
 public:
  FolderDataset(std::string name, std::vector<FramePaths> frames, StereoCamera camera, cv::Size raw_size,
                Trajectory truth, std::optional<StereoRectifier> rectifier = std::nullopt)
      : name_(std::move(name)),
        frames_(std::move(frames)),
        camera_(std::move(camera)),
        raw_size_(raw_size),
        truth_(std::move(truth)),
        rectifier_(std::move(rectifier)) {}

  std::string name() const override { return name_; }
  std::size_t size() const override { return frames_.size(); }
  const StereoCamera& camera() const override { return camera_; }
  const Trajectory& groundTruth() const override { return truth_; }

  Result<StereoImages> frame(std::size_t i) const override {
    using R = Result<StereoImages>;
    if (i >= frames_.size())
      return R::failure(name_ + ": frame " + std::to_string(i) + " of " + std::to_string(frames_.size()));
    StereoImages out{frames_[i].stamp_ns, {}, {}};
    for (int side = 0; side < 2; ++side) {
      const std::string& path = side == 0 ? frames_[i].left : frames_[i].right;
      cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
      if (image.empty()) return R::failure(path + ": cannot read the image");
      if (image.size() != raw_size_)
        return R::failure(path + ": " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                          " pixels, the calibration is for " + std::to_string(raw_size_.width) + "x" +
                          std::to_string(raw_size_.height));
      (side == 0 ? out.left : out.right) = image;
    }
    if (rectifier_) {
      auto rectified = rectifier_->rectify(out.left, out.right);
      if (!rectified) return R::failure(frames_[i].left + ": " + rectified.error());
      out.left = rectified->first;
      out.right = rectified->second;
    }
    return R::success(std::move(out));
  }

 private:
  std::string name_;
  std::vector<FramePaths> frames_;
  StereoCamera camera_;
  cv::Size raw_size_;
  Trajectory truth_;
  std::optional<StereoRectifier> rectifier_;  // empty: already rectified
};

std::string folderName(const std::string& folder) {
  fs::path p = fs::path(folder).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string();
}

// Comma- or space-separated fields of a line.
std::vector<std::string> split(const std::string& line, char separator) {
  std::vector<std::string> out;
  std::stringstream s(line);
  for (std::string f; std::getline(s, f, separator);) {
    const std::size_t a = f.find_first_not_of(" \t\r"), b = f.find_last_not_of(" \t\r");
    out.push_back(a == std::string::npos ? "" : f.substr(a, b - a + 1));
  }
  return out;
}

bool toInt64(const std::string& s, std::int64_t* v) {
  try {
    std::size_t used = 0;
    *v = std::stoll(s, &used);
    return used == s.size();
  } catch (const std::exception&) {
    return false;
  }
}

bool toDouble(const std::string& s, double* v) {
  try {
    std::size_t used = 0;
    *v = std::stod(s, &used);
    return used == s.size() && std::isfinite(*v);
  } catch (const std::exception&) {
    return false;
  }
}

bool skipLine(const std::string& line) {
  const std::size_t first = line.find_first_not_of(" \t\r");
  return first == std::string::npos || line[first] == '#';
}

Pose orthonormalised(const Eigen::Matrix4d& T) {
  return makePose(Eigen::Quaterniond(Eigen::Matrix3d(T.topLeftCorner<3, 3>())).normalized(),
                  Eigen::Vector3d(T.topRightCorner<3, 1>()));
}

// ---- EuRoC ------------------------------------------------------------------------------------

struct EurocCamera {
  double fu, fv, cu, cv;
  std::vector<double> distortion;  // k1 k2 p1 p2 [k3]
  Pose T_BS;
  cv::Size size;
  std::vector<std::pair<std::int64_t, std::string>> images;  // stamp, path
};

Result<std::vector<double>> numbers(const YAML::Node& node, const std::string& key, std::size_t n_min,
                                    std::size_t n_max) {
  using R = Result<std::vector<double>>;
  if (!node || !node.IsSequence() || node.size() < n_min || node.size() > n_max)
    return R::failure(key + " must be a list of " + std::to_string(n_min) +
                      (n_max != n_min ? " to " + std::to_string(n_max) : "") + " numbers");
  std::vector<double> v;
  try {
    for (const auto& x : node) v.push_back(x.as<double>());
  } catch (const YAML::Exception&) {
    return R::failure(key + " must hold numbers");
  }
  for (double x : v)
    if (!std::isfinite(x)) return R::failure(key + " must hold finite numbers");
  return R::success(v);
}

Result<EurocCamera> readEurocCamera(const fs::path& dir) {
  using R = Result<EurocCamera>;
  EurocCamera cam;
  const std::string yaml_file = (dir / "sensor.yaml").string();
  std::ifstream yaml_in(yaml_file);
  if (!yaml_in) return R::failure(yaml_file + ": cannot open");
  // EuRoC files start with the OpenCV directive "%YAML:1.0", which yaml-cpp rejects.
  std::string text, line;
  while (std::getline(yaml_in, line))
    if (line.rfind('%', 0) != 0) text += line + "\n";
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return R::failure(yaml_file + ": not valid YAML: " + e.what());
  }
  if (!root.IsMap()) return R::failure(yaml_file + ": not a YAML map");
  const auto str = [&](const char* key) {
    return root[key] && root[key].IsScalar() ? root[key].as<std::string>() : "";
  };
  if (const std::string model = str("camera_model"); !model.empty() && model != "pinhole")
    return R::failure(yaml_file + ": camera_model '" + model + "' is not supported (pinhole)");
  if (const std::string model = str("distortion_model"); !model.empty() && model != "radial-tangential")
    return R::failure(yaml_file + ": distortion_model '" + model + "' is not supported (radial-tangential)");
  const auto intrinsics = numbers(root["intrinsics"], "intrinsics", 4, 4);
  if (!intrinsics) return R::failure(yaml_file + ": " + intrinsics.error());
  const auto distortion = root["distortion_coefficients"]
                              ? numbers(root["distortion_coefficients"], "distortion_coefficients", 4, 5)
                              : Result<std::vector<double>>::success({0, 0, 0, 0});
  if (!distortion) return R::failure(yaml_file + ": " + distortion.error());
  const auto resolution = numbers(root["resolution"], "resolution", 2, 2);
  if (!resolution) return R::failure(yaml_file + ": " + resolution.error());
  const YAML::Node tbs = root["T_BS"];
  const auto T = numbers(tbs && tbs.IsMap() ? tbs["data"] : YAML::Node(), "T_BS.data", 16, 16);
  if (!T) return R::failure(yaml_file + ": " + T.error());
  const auto& k = *intrinsics;
  if (!(k[0] > 0 && k[1] > 0)) return R::failure(yaml_file + ": intrinsics fu, fv must be positive");
  cam.fu = k[0], cam.fv = k[1], cam.cu = k[2], cam.cv = k[3];
  cam.distortion = *distortion;
  cam.size = cv::Size(static_cast<int>((*resolution)[0]), static_cast<int>((*resolution)[1]));
  if (cam.size.width <= 0 || cam.size.height <= 0) return R::failure(yaml_file + ": resolution must be positive");
  Eigen::Matrix4d M;
  for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = (*T)[i];
  cam.T_BS = orthonormalised(M);

  const std::string csv = (dir / "data.csv").string();
  std::ifstream in(csv);
  if (!in) return R::failure(csv + ": cannot open");
  int number = 0;
  for (std::string l; std::getline(in, l);) {
    ++number;
    if (skipLine(l)) continue;
    const std::vector<std::string> f = split(l, ',');
    std::int64_t stamp = 0;
    if (f.size() < 2 || !toInt64(f[0], &stamp) || f[1].empty())
      return R::failure(csv + ":" + std::to_string(number) + ": expected 'timestamp [ns],filename', got '" + l + "'");
    cam.images.emplace_back(stamp, (dir / "data" / f[1]).string());
  }
  if (cam.images.empty()) return R::failure(csv + ": no images listed");
  std::sort(cam.images.begin(), cam.images.end());
  return R::success(std::move(cam));
}

// The body poses of state_groundtruth_estimate0/data.csv, by stamp; empty when the file is absent.
Result<std::map<std::int64_t, Pose>> readEurocTruth(const fs::path& file) {
  using R = Result<std::map<std::int64_t, Pose>>;
  std::map<std::int64_t, Pose> out;
  std::ifstream in(file);
  if (!in) return R::success(out);
  int number = 0;
  for (std::string l; std::getline(in, l);) {
    ++number;
    if (skipLine(l)) continue;
    const std::vector<std::string> f = split(l, ',');
    std::int64_t stamp = 0;
    double v[7] = {0, 0, 0, 0, 0, 0, 0};
    bool ok = f.size() >= 8 && toInt64(f[0], &stamp);
    for (int i = 0; ok && i < 7; ++i) ok = toDouble(f[1 + i], &v[i]);
    const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
    if (!ok || !(q.norm() > 0.5))
      return R::failure(file.string() + ":" + std::to_string(number) +
                        ": expected 'timestamp [ns],px,py,pz,qw,qx,qy,qz,...', got '" + l + "'");
    out[stamp] = makePose(q.normalized(), Eigen::Vector3d(v[0], v[1], v[2]));
  }
  return R::success(out);
}

// The body pose at a stamp: interpolated between the samples either side when they are close
// (EuRoC's Vicon runs at 100-200 Hz, not at the camera stamps).
std::optional<Pose> bodyPoseAt(const std::map<std::int64_t, Pose>& truth, std::int64_t stamp) {
  constexpr std::int64_t kMaxGapNs = 100'000'000;
  const auto hi = truth.lower_bound(stamp);
  if (hi == truth.end()) return std::nullopt;
  if (hi->first == stamp) return hi->second;
  if (hi == truth.begin()) return std::nullopt;
  const auto lo = std::prev(hi);
  if (hi->first - lo->first > kMaxGapNs) return std::nullopt;
  const double a = static_cast<double>(stamp - lo->first) / static_cast<double>(hi->first - lo->first);
  const Eigen::Quaterniond q0(lo->second.linear()), q1(hi->second.linear());
  return makePose(q0.slerp(a, q1), (1 - a) * lo->second.translation() + a * hi->second.translation());
}

bool allZero(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return x == 0.0; });
}

cv::Mat cvMatrix(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < out.rows; ++r)
    for (int c = 0; c < out.cols; ++c) out.at<double>(r, c) = m(r, c);
  return out;
}

cv::Mat cameraMatrix(const EurocCamera& c) { return (cv::Mat_<double>(3, 3) << c.fu, 0, c.cu, 0, c.fv, c.cv, 0, 0, 1); }

}  // namespace

Result<std::unique_ptr<StereoDataset>> openEuroc(const std::string& folder) {
  using R = Result<std::unique_ptr<StereoDataset>>;
  fs::path mav0 = fs::path(folder) / "mav0";
  if (!fs::is_directory(mav0) && fs::is_directory(fs::path(folder) / "cam0")) mav0 = folder;  // given mav0 itself
  if (!fs::is_directory(mav0 / "cam0") || !fs::is_directory(mav0 / "cam1"))
    return R::failure(folder + ": not an EuRoC ASL folder (no mav0/cam0 and mav0/cam1)");
  auto cam0 = readEurocCamera(mav0 / "cam0");
  if (!cam0) return R::failure(cam0.error());
  auto cam1 = readEurocCamera(mav0 / "cam1");
  if (!cam1) return R::failure(cam1.error());
  const EurocCamera &c0 = *cam0, &c1 = *cam1;
  if (c0.size != c1.size) return R::failure(folder + ": cam0 and cam1 have different resolutions");

  // Pairs by stamp (the VI sensor triggers both cameras together; 1 ms of slack for rounding).
  std::vector<FramePaths> frames;
  std::map<std::int64_t, std::string> right(c1.images.begin(), c1.images.end());
  for (const auto& [stamp, path] : c0.images) {
    auto it = right.lower_bound(stamp - 1'000'000);
    if (it != right.end() && it->first <= stamp + 1'000'000) frames.push_back({stamp, path, it->second});
  }
  if (frames.empty()) return R::failure(folder + ": cam0 and cam1 share no timestamps");

  // cam0 -> cam1, as stereoRectify wants it: p1 = R p0 + T.
  const Pose T_c1_c0 = c1.T_BS.inverse() * c0.T_BS;
  const Eigen::Matrix3d R01 = T_c1_c0.linear();
  const Eigen::Vector3d t01 = T_c1_c0.translation();
  const double b = t01.norm();
  Eigen::Matrix3d R_rect = Eigen::Matrix3d::Identity();  // unrectified cam0 -> rectified left
  std::optional<StereoRectifier> rectifier;
  std::optional<StereoCamera> camera;
  const double f_tol = 1e-9 * std::max(c0.fu, 1.0);
  const bool already_rectified = allZero(c0.distortion) && allZero(c1.distortion) && rotationAngle(R01) < 1e-6 &&
                                 t01.x() < 0 && std::hypot(t01.y(), t01.z()) < 1e-6 * b &&
                                 std::abs(c0.fu - c1.fu) < f_tol && std::abs(c0.fv - c1.fv) < f_tol &&
                                 std::abs(c0.cu - c1.cu) < f_tol && std::abs(c0.cv - c1.cv) < f_tol;
  if (already_rectified) {
    // The world's sequences: rectified already, so the images are used as they are (no resampling).
    camera.emplace(PinholeCamera(c0.fu, c0.fv, c0.cu, c0.cv, c0.size.width, c0.size.height), b, c0.cu);
  } else {
    cv::Mat R1, R2, P1, P2, Q;
    // alpha 0: only valid pixels in the rectified images; zero disparity: cx equal in both.
    cv::stereoRectify(cameraMatrix(c0), cv::Mat(c0.distortion, true), cameraMatrix(c1), cv::Mat(c1.distortion, true),
                      c0.size, cvMatrix(R01), cvMatrix(t01), R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0.0, c0.size);
    const double tx = P2.at<double>(0, 3);
    if (!(tx < 0) || std::abs(P2.at<double>(1, 3)) > 1e-6 * std::abs(tx))
      return R::failure(folder +
                        ": cam1 is not to the right of cam0 (T_BS), the pair cannot be rectified side by side");
    // The calibration as ROS would carry it (K, D of the raw camera, R, P of the rectified one), and
    // the rectifier the node uses for raw pairs.
    CameraInfo info[2];
    const EurocCamera* cams[2] = {&c0, &c1};
    const cv::Mat* Rs[2] = {&R1, &R2};
    const cv::Mat* Ps[2] = {&P1, &P2};
    for (int k = 0; k < 2; ++k) {
      info[k].width = c0.size.width;
      info[k].height = c0.size.height;
      info[k].distortion_model = "plumb_bob";
      info[k].D = cams[k]->distortion;
      info[k].D.resize(5, 0.0);  // radial-tangential k1 k2 p1 p2 (+ k3)
      info[k].K << cams[k]->fu, 0, cams[k]->cu, 0, cams[k]->fv, cams[k]->cv, 0, 0, 1;
      cv::cv2eigen(*Rs[k], info[k].R);
      cv::cv2eigen(*Ps[k], info[k].P);
    }
    auto created = StereoRectifier::create(info[0], info[1]);
    if (!created) return R::failure(folder + ": " + created.error());
    R_rect = info[0].R;
    camera.emplace(created->camera());
    rectifier.emplace(std::move(created.value()));
  }

  const fs::path truth_file = mav0 / "state_groundtruth_estimate0" / "data.csv";
  const auto body = readEurocTruth(truth_file);
  if (!body) return R::failure(body.error());
  // The rectified left optical frame: T_W_B * T_B_cam0 * T_cam0_rect, where T_cam0_rect = R_rect^T.
  const Pose T_B_rect = c0.T_BS * makePose(Eigen::Matrix3d(R_rect.transpose()), Eigen::Vector3d::Zero());
  Trajectory truth;
  for (const FramePaths& f : frames)
    if (const auto T_W_B = bodyPoseAt(*body, f.stamp_ns)) truth.push_back({f.stamp_ns, *T_W_B * T_B_rect});

  return R::success(std::make_unique<FolderDataset>("EuRoC " + folderName(folder), std::move(frames), *camera, c0.size,
                                                    std::move(truth), std::move(rectifier)));
}

// ---- KITTI ------------------------------------------------------------------------------------

Result<std::unique_ptr<StereoDataset>> openKitti(const std::string& sequence_folder, const std::string& poses_file) {
  using R = Result<std::unique_ptr<StereoDataset>>;
  const fs::path seq(sequence_folder);
  if (!fs::is_directory(seq / "image_0") || !fs::is_directory(seq / "image_1"))
    return R::failure(sequence_folder + ": not a KITTI odometry sequence (no image_0/ and image_1/)");

  // calib.txt: "P0: 12 numbers" (rectified projection of camera 0), "P1: ..." (camera 1).
  const std::string calib = (seq / "calib.txt").string();
  std::ifstream calib_in(calib);
  if (!calib_in) return R::failure(calib + ": cannot open");
  std::map<std::string, Eigen::Matrix<double, 3, 4>> P;
  for (std::string l; std::getline(calib_in, l);) {
    std::istringstream s(l);
    std::string key;
    s >> key;
    if (key != "P0:" && key != "P1:") continue;
    Eigen::Matrix<double, 3, 4> m;
    for (int i = 0; i < 12; ++i)
      if (!(s >> m(i / 4, i % 4))) return R::failure(calib + ": " + key + " needs 12 numbers");
    P[key.substr(0, 2)] = m;
  }
  if (!P.count("P0") || !P.count("P1")) return R::failure(calib + ": no P0 and P1 lines");
  const auto &P0 = P["P0"], &P1 = P["P1"];
  const double fx = P0(0, 0), baseline = (P0(0, 3) - P1(0, 3)) / P1(0, 0);
  if (!(fx > 0) || !(P0(1, 1) > 0) || !(baseline > 0))
    return R::failure(calib + ": P0 / P1 are not a rectified pair with camera 1 to the right");

  const std::string times_file = (seq / "times.txt").string();
  std::ifstream times_in(times_file);
  if (!times_in) return R::failure(times_file + ": cannot open");
  std::vector<std::int64_t> stamps;
  int number = 0;
  for (std::string l; std::getline(times_in, l);) {
    ++number;
    if (skipLine(l)) continue;
    double t = 0;
    std::string first;
    std::istringstream(l) >> first;
    if (!toDouble(first, &t))
      return R::failure(times_file + ":" + std::to_string(number) + ": not a time in seconds: '" + l + "'");
    stamps.push_back(std::llround(t * 1e9));
  }

  // Frames by the numbered PNGs of image_0 (trimmed copies may hold fewer than times.txt lists).
  std::vector<std::pair<std::int64_t, std::string>> names;
  for (const auto& e : fs::directory_iterator(seq / "image_0")) {
    if (e.path().extension() != ".png") continue;
    std::int64_t index = -1;
    if (!toInt64(e.path().stem().string(), &index) || index < 0)
      return R::failure(e.path().string() + ": not a numbered frame (NNNNNN.png)");
    if (index >= static_cast<std::int64_t>(stamps.size()))
      return R::failure(e.path().string() + ": frame " + std::to_string(index) + " has no time in " + times_file);
    names.emplace_back(index, e.path().filename().string());
  }
  if (names.empty()) return R::failure((seq / "image_0").string() + ": no PNG images");
  std::sort(names.begin(), names.end());
  std::vector<FramePaths> frames;
  for (const auto& [index, name] : names)
    frames.push_back({stamps[static_cast<std::size_t>(index)], (seq / "image_0" / name).string(),
                      (seq / "image_1" / name).string()});

  const cv::Mat first = cv::imread(frames.front().left, cv::IMREAD_GRAYSCALE);
  if (first.empty()) return R::failure(frames.front().left + ": cannot read the image");
  const StereoCamera camera(PinholeCamera(fx, P0(1, 1), P0(0, 2), P0(1, 2), first.cols, first.rows), baseline,
                            P1(0, 2));

  // Poses: camera 0 (the rectified left camera) in the first frame's camera 0, 3x4 row-major.
  std::string poses = poses_file;
  if (poses.empty()) {
    const fs::path beside =
        seq.lexically_normal().parent_path().parent_path() / "poses" / (folderName(sequence_folder) + ".txt");
    if (fs::exists(beside))
      poses = beside.string();
    else if (fs::exists(seq / "poses.txt"))
      poses = (seq / "poses.txt").string();
  }
  Trajectory truth;
  if (!poses.empty()) {
    std::ifstream in(poses);
    if (!in) return R::failure(poses + ": cannot open");
    std::vector<Pose> all;
    number = 0;
    for (std::string l; std::getline(in, l);) {
      ++number;
      if (skipLine(l)) continue;
      std::istringstream s(l);
      Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
      for (int i = 0; i < 12; ++i)
        if (!(s >> M(i / 4, i % 4)))
          return R::failure(poses + ":" + std::to_string(number) + ": expected 12 numbers (3x4 row-major)");
      all.push_back(orthonormalised(M));
    }
    for (const auto& [index, name] : names) {
      if (index >= static_cast<std::int64_t>(all.size()))
        return R::failure(poses + ": " + std::to_string(all.size()) + " poses, none for frame " + name);
      truth.push_back({stamps[static_cast<std::size_t>(index)], all[static_cast<std::size_t>(index)]});
    }
  }
  return R::success(std::make_unique<FolderDataset>("KITTI " + folderName(sequence_folder), std::move(frames), camera,
                                                    first.size(), std::move(truth)));
}

Result<std::unique_ptr<StereoDataset>> openDataset(const std::string& folder) {
  using R = Result<std::unique_ptr<StereoDataset>>;
  const fs::path p(folder);
  if (!fs::is_directory(p)) return R::failure(folder + ": no such folder");
  if (fs::is_directory(p / "mav0") || (fs::is_directory(p / "cam0") && fs::is_directory(p / "cam1")))
    return openEuroc(folder);
  if (fs::is_directory(p / "image_0") && fs::exists(p / "calib.txt")) return openKitti(folder);
  return R::failure(folder +
                    ": not a dataset folder: expected mav0/cam0, mav0/cam1 (EuRoC ASL) or image_0/, image_1/, "
                    "calib.txt, times.txt (a KITTI odometry sequence)");
}

}  // namespace planetary_perception::stereo_slam
