// stereo_slam_eval: runs the stereo SLAM on a dataset folder (EuRoC ASL, KITTI odometry, the
// world's EuRoC sequences) or on a bag of rectified stereo images, and reports the accuracy
// against the ground truth (ATE after SE(3) and Sim(3) alignment, KITTI-style RPE), the tracking
// and the time per frame; writes the trajectories (TUM), a plot and the summary.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>

#include <geometry_msgs/PoseStamped.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/common/config.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/stereo_slam/datasets.h"
#include "planetary_perception/stereo_slam/slam.h"
#include "planetary_perception/stereo_slam/trajectory.h"

namespace fs = std::filesystem;
namespace pp = planetary_perception;
namespace ss = planetary_perception::stereo_slam;
namespace glue = planetary_perception::glue;

namespace {

std::string withoutLeadingSlash(const std::string& topic) {
  return !topic.empty() && topic[0] == '/' ? topic.substr(1) : topic;
}

// "<ns>/image_rect" -> "<ns>/camera_info", the image_transport convention.
std::string infoTopic(const std::string& image_topic) {
  const std::size_t slash = image_topic.rfind('/');
  return (slash == std::string::npos ? std::string() : image_topic.substr(0, slash + 1)) + "camera_info";
}

cv::Mat grey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat g;
  cv::cvtColor(image, g, cv::COLOR_BGR2GRAY);
  return g;
}

// Stereo pairs of a bag: left and right images with the same header stamp, in bag order.
class BagSource {
 public:
  static pp::Result<std::unique_ptr<BagSource>> open(const std::string& path, const std::string& left_topic,
                                                     const std::string& right_topic, const std::string& truth_topic) {
    using R = pp::Result<std::unique_ptr<BagSource>>;
    std::unique_ptr<BagSource> s(new BagSource);
    s->topics_[0] = withoutLeadingSlash(left_topic);
    s->topics_[1] = withoutLeadingSlash(right_topic);
    try {
      s->bag_.open(path, rosbag::bagmode::Read);
    } catch (const rosbag::BagException& e) {
      return R::failure(path + ": " + e.what());
    }
    // First pass: the calibration (the first camera_info of each camera) and the optional truth.
    const std::string info[2] = {withoutLeadingSlash(infoTopic(left_topic)),
                                 withoutLeadingSlash(infoTopic(right_topic))};
    const std::string truth = withoutLeadingSlash(truth_topic);
    std::optional<pp::CameraInfo> infos[2];
    std::set<std::string> seen;
    try {
      rosbag::View all(s->bag_);
      for (const rosbag::MessageInstance& m : all) {
        const std::string topic = withoutLeadingSlash(m.getTopic());
        seen.insert(m.getTopic());
        for (int c = 0; c < 2; ++c)
          if (topic == info[c] && !infos[c])
            if (auto msg = m.instantiate<sensor_msgs::CameraInfo>()) infos[c] = glue::toCameraInfo(*msg);
        if (!truth.empty() && topic == truth)
          if (auto msg = m.instantiate<geometry_msgs::PoseStamped>())
            s->truth_.push_back({static_cast<std::int64_t>(msg->header.stamp.toNSec()), glue::toPose(msg->pose)});
        if ((infos[0] && infos[1] && truth.empty())) break;
      }
    } catch (const rosbag::BagException& e) {
      return R::failure(path + ": " + e.what());
    }
    std::string topics;
    for (const std::string& t : seen) topics += " " + t;
    for (int c = 0; c < 2; ++c)
      if (!infos[c])
        return R::failure(path + ": no sensor_msgs/CameraInfo on /" + info[c] + " (topics read:" + topics + ")");
    if (!truth.empty() && s->truth_.empty())
      return R::failure(path + ": no geometry_msgs/PoseStamped on /" + truth + " (topics read:" + topics + ")");
    auto camera = pp::StereoCamera::fromCameraInfo(*infos[0], *infos[1]);
    if (!camera)
      return R::failure(path + ": the camera_info of /" + info[0] + " and /" + info[1] + ": " + camera.error());
    s->camera_.emplace(*camera);
    s->view_ = std::make_unique<rosbag::View>(s->bag_);
    s->it_ = s->view_->begin();
    return R::success(std::move(s));
  }

  const pp::StereoCamera& camera() const { return *camera_; }
  const ss::Trajectory& truth() const { return truth_; }

  /// The next pair; empty at the end of the bag.
  pp::Result<std::optional<ss::StereoImages>> next() {
    using R = pp::Result<std::optional<ss::StereoImages>>;
    try {
      for (; it_ != view_->end(); ++it_) {
        const std::string topic = withoutLeadingSlash(it_->getTopic());
        const int side = topic == topics_[0] ? 0 : topic == topics_[1] ? 1 : -1;
        if (side < 0) continue;
        auto msg = it_->instantiate<sensor_msgs::Image>();
        if (!msg) continue;
        auto image = glue::toMono8OrBgr8(*msg);
        if (!image)
          return R::failure("/" + topic + " at " + std::to_string(msg->header.stamp.toSec()) + ": " + image.error());
        const std::int64_t stamp = static_cast<std::int64_t>(msg->header.stamp.toNSec());
        pending_[side][stamp] = grey(*image);
        auto other = pending_[1 - side].find(stamp);
        if (other == pending_[1 - side].end()) continue;
        ss::StereoImages pair{stamp, side == 0 ? pending_[0][stamp] : other->second,
                              side == 1 ? pending_[1][stamp] : other->second};
        // Images older than a completed pair will never find their partner.
        for (auto& p : pending_) p.erase(p.begin(), p.upper_bound(stamp));
        ++it_;
        return R::success(std::move(pair));
      }
    } catch (const rosbag::BagException& e) {
      return R::failure(std::string("bag: ") + e.what());
    }
    return R::success(std::nullopt);
  }

 private:
  BagSource() = default;
  rosbag::Bag bag_;
  std::string topics_[2];
  std::optional<pp::StereoCamera> camera_;
  ss::Trajectory truth_;
  std::unique_ptr<rosbag::View> view_;
  rosbag::View::iterator it_;
  std::map<std::int64_t, cv::Mat> pending_[2];
};

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size() / 2;
  return v.size() % 2 ? v[n] : 0.5 * (v[n - 1] + v[n]);
}

// x_truth = s R x + t applied to whole poses (the rotation turns the orientation too).
std::vector<pp::Pose> applyAlignment(const std::vector<pp::Pose>& poses, const ss::Alignment& a) {
  std::vector<pp::Pose> out;
  const pp::Pose& T = a.T_truth_estimate;
  for (const pp::Pose& p : poses)
    out.push_back(pp::makePose(Eigen::Matrix3d(T.linear() * p.linear()),
                               Eigen::Vector3d(T.linear() * (a.scale * p.translation()) + T.translation())));
  return out;
}

// The top view: KITTI's poses are in the first camera's frame (y down), so x-z; EuRoC's and the
// world's frames have z up.
std::string topAxes(const std::string& dataset_name) { return dataset_name.rfind("KITTI", 0) == 0 ? "xz" : "xy"; }

// Segment lengths for the RPE: KITTI's 100..800 m on long paths, else a tenth to a half of the
// path; none on a path under a metre, where the per-metre errors would be noise over millimetres.
std::vector<double> rpeLengths(double path_m) {
  if (path_m >= 800) return {100, 200, 300, 400, 500, 600, 700, 800};
  std::vector<double> out;
  if (path_m < 1.0) return out;
  for (int k = 1; k <= 5; ++k) {
    const double l = 0.1 * k * path_m;
    const double p = std::pow(10.0, std::floor(std::log10(l)) - 1);  // two significant digits
    out.push_back(std::round(l / p) * p);
  }
  return out;
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data, bag_path, left_topic = "/fetch_camera/left/image_rect",
                              right_topic = "/fetch_camera/right/image_rect", truth_file, truth_topic, config_file,
                              features, vocabulary, out, plot_axes = "auto";
  int max_frames = 0;
  double max_dt_ms = 5.0;
  std::vector<double> lengths;
  bool quiet = false;
  pp::CommandLine cli("stereo_slam_eval",
                      "Runs the stereo SLAM on a dataset folder (--data: EuRoC ASL, the world's EuRoC sequences, or\n"
                      "a KITTI odometry sequence) or on a bag of rectified images (--bag; camera_info beside the\n"
                      "image topics) and reports frames, tracked frames, keyframes, loops, ATE (RMSE after SE(3) and\n"
                      "Sim(3) alignment), RPE (KITTI-style, % and deg/m) and time per frame. With --out: the\n"
                      "estimate, the ground truth of the evaluated frames and the keyframes (TUM), trajectory.png\n"
                      "and summary.txt.");
  cli.option("data", data, "dataset folder (EuRoC: the one holding mav0/; KITTI: sequences/NN)");
  cli.option("bag", bag_path, "rosbag with rectified stereo images");
  cli.option("left-topic", left_topic, "bag: left image topic (camera_info from <ns>/camera_info)");
  cli.option("right-topic", right_topic, "bag: right image topic");
  cli.option("truth", truth_file, "ground truth of the left camera, TUM file (replaces the dataset's)");
  cli.option("truth-topic", truth_topic,
             "bag: ground truth as geometry_msgs/PoseStamped (e.g. /ground_truth/camera_pose)");
  cli.option("config", config_file, "YAML with a slam: section (default: config/stereo_slam.yaml if it exists)");
  cli.option("features", features, "akaze or orb (overrides the config)");
  cli.option("vocabulary", vocabulary, "bag-of-words vocabulary for loop closure (overrides the config)");
  cli.option("frames", max_frames, "process at most this many frames (0: all)");
  cli.option("rpe-lengths", lengths,
             "RPE segment lengths [m] (default: KITTI's 100..800 m; 10..50 % of paths from 1 to 800 m)");
  cli.option("max-dt-ms", max_dt_ms, "association tolerance between estimate and truth stamps [ms]");
  cli.option("plot-axes", plot_axes, "top view of the plot: xy, xz or auto (xz for KITTI, else xy)");
  cli.option("out", out, "output folder");
  cli.flag("quiet", quiet, "no progress lines");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (data.empty() == bag_path.empty()) return cli.fail("give one of --data DIR and --bag FILE", 2);
  if (!features.empty() && features != "akaze" && features != "orb")
    return cli.fail("--features must be akaze or orb, not '" + features + "'", 2);
  if (plot_axes != "auto" && plot_axes != "xy" && plot_axes != "xz")
    return cli.fail("--plot-axes must be auto, xy or xz", 2);
  if (max_frames < 0 || !(max_dt_ms >= 0)) return cli.fail("--frames and --max-dt-ms must not be negative", 2);
  if (!truth_topic.empty() && bag_path.empty()) return cli.fail("--truth-topic needs --bag", 2);

  // Options: the config's slam: section, then the overrides.
  ss::SlamOptions options;
  std::string config_text = "library defaults";
  if (config_file.empty() && fs::exists("config/stereo_slam.yaml")) config_file = "config/stereo_slam.yaml";
  try {
    if (!config_file.empty()) {
      pp::ConfigReader root = pp::ConfigReader::fromFile(config_file);
      pp::ConfigReader slam = root.child("slam", true);
      options = ss::SlamOptions::fromConfig(slam);
      slam.finish();
      config_text = config_file;
    }
  } catch (const pp::ConfigError& e) {
    return cli.fail(e.what(), 2);
  }
  if (!features.empty()) options.features.type = features;
  if (!vocabulary.empty()) options.loop.vocabulary = vocabulary;
  // A relative vocabulary in a config is meant from the package root, the config folder's parent.
  if (const fs::path v(options.loop.vocabulary);
      !v.empty() && v.is_relative() && !fs::exists(v) && !config_file.empty())
    for (const fs::path& base :
         {fs::path(config_file).parent_path(), fs::path(config_file).parent_path().parent_path()})
      if (fs::exists(base / v)) {
        options.loop.vocabulary = (base / v).string();
        break;
      }
  if (const std::string p = options.problem(); !p.empty()) return cli.fail("options: " + p, 2);

  // The source of the frames.
  std::unique_ptr<ss::StereoDataset> dataset;
  std::unique_ptr<BagSource> bag;
  std::string name;
  ss::Trajectory truth;
  std::size_t total = 0;
  if (!data.empty()) {
    auto d = ss::openDataset(data);
    if (!d) return cli.fail(d.error(), 1);
    dataset = std::move(d.value());
    name = dataset->name();
    truth = dataset->groundTruth();
    total = dataset->size();
  } else {
    auto b = BagSource::open(bag_path, left_topic, right_topic, truth_topic);
    if (!b) return cli.fail(b.error(), 1);
    bag = std::move(b.value());
    name = fs::path(bag_path).filename().string();
    truth = bag->truth();
  }
  if (!truth_file.empty()) {
    auto t = ss::readTum(truth_file);
    if (!t) return cli.fail(t.error(), 1);
    truth = std::move(t.value());
  }
  const pp::StereoCamera& camera = dataset ? dataset->camera() : bag->camera();
  auto created = ss::StereoSlam::create(camera, options);
  if (!created) return cli.fail(created.error(), 1);
  ss::StereoSlam& slam = *created.value();
  if (!quiet)
    std::fprintf(stderr, "stereo_slam_eval: %s, %dx%d, baseline %.3f m, %s features, config: %s\n", name.c_str(),
                 camera.left().width(), camera.left().height(), camera.baseline(), options.features.type.c_str(),
                 config_text.c_str());

  // The run.
  std::vector<double> ms;
  int tracked = 0, keyframes = 0, lost = 0;
  for (std::size_t i = 0; max_frames == 0 || i < static_cast<std::size_t>(max_frames); ++i) {
    ss::StereoImages images;
    if (dataset) {
      if (i >= total) break;
      auto f = dataset->frame(i);
      if (!f) return cli.fail(f.error(), 1);
      images = std::move(f.value());
    } else {
      auto f = bag->next();
      if (!f) return cli.fail(f.error(), 1);
      if (!f.value()) break;
      images = std::move(*f.value());
    }
    const auto start = std::chrono::steady_clock::now();
    const auto r = slam.process(images.stamp_ns, images.left, images.right);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    if (!r) return cli.fail("frame " + std::to_string(i) + ": " + r.error(), 1);
    tracked += r->state == ss::TrackingState::kTracking;
    keyframes += r->keyframe;
    if (r->state == ss::TrackingState::kLost) ++lost;
    if (!quiet && (i % 50 == 0 || (r->state != ss::TrackingState::kTracking && !r->message.empty())))
      std::fprintf(stderr, "  frame %zu: %s, %d features, %d stereo, %d tracked%s%s%s%s\n", i, ss::toString(r->state),
                   r->features, r->stereo_matches, r->tracked, r->keyframe ? ", keyframe" : "",
                   r->loop_closed ? ", loop closed" : "", r->message.empty() ? "" : ": ", r->message.c_str());
  }
  const int frames = static_cast<int>(ms.size());
  if (frames == 0)
    return cli.fail(dataset ? "no frames to process"
                            : bag_path + ": no stereo pairs (equal stamps) on " + left_topic + " and " + right_topic,
                    1);

  // Evaluation.
  const ss::Trajectory estimate = slam.trajectory();
  const ss::Trajectory keyframe_poses = slam.keyframeTrajectory();
  const ss::Associated pairs = ss::associate(estimate, truth, static_cast<std::int64_t>(std::llround(max_dt_ms * 1e6)));
  std::ostringstream table;
  const auto row = [&table](const std::string& what, const std::string& value) {
    char buf[512];
    std::snprintf(buf, sizeof buf, "  %-26s %s\n", what.c_str(), value.c_str());
    table << buf;
  };
  table << "stereo_slam_eval: " << name << " (" << camera.left().width() << "x" << camera.left().height() << ", "
        << options.features.type << " features, config: " << config_text << ")\n";
  row("frames", std::to_string(frames));
  row("tracked frames", fmt("%.1f %%", 100.0 * tracked / frames) + " (" + std::to_string(tracked) + ", lost " +
                            std::to_string(lost) + ")");
  row("keyframes", std::to_string(keyframe_poses.empty() ? keyframes : static_cast<int>(keyframe_poses.size())));
  row("loops closed", std::to_string(slam.loopsClosed()));
  std::optional<ss::AteResult> se3;
  if (truth.empty()) {
    row("ground truth", "none");
  } else {
    const double path_m = ss::pathLength(pairs.truth);
    row("evaluated poses", std::to_string(pairs.stamps_ns.size()) + " of " + std::to_string(estimate.size()) +
                               " estimated (" + fmt("%.2f m", path_m) + " of ground-truth path)");
    const auto ate = ss::absoluteTrajectoryError(pairs, false);
    if (ate) {
      se3 = *ate;
      row("ATE SE(3) RMSE",
          fmt("%.4f m", ate->rmse_m) + fmt(" (median %.4f", ate->median_m) + fmt(", max %.4f m)", ate->max_m));
    } else {
      row("ATE SE(3) RMSE", "n/a: " + ate.error());
    }
    if (!pairs.estimate.empty()) {
      // Drift as a rover sees it: the estimate anchored at the first pose (no fit), the last
      // pose's position error against the distance travelled; after a loop closure, what is left.
      const pp::Pose anchor = pairs.truth.front() * pairs.estimate.front().inverse();
      const double end_m = (anchor * pairs.estimate.back().translation() - pairs.truth.back().translation()).norm();
      row("final drift",
          fmt("%.4f m", end_m) + (path_m > 0 ? fmt(" (%.3f %% of the path)", 100.0 * end_m / path_m) : ""));
    }
    const auto sim3 = ss::absoluteTrajectoryError(pairs, true);
    row("ATE Sim(3) RMSE",
        sim3 ? fmt("%.4f m", sim3->rmse_m) + fmt(" (scale %.4f)", sim3->alignment.scale) : "n/a: " + sim3.error());
    const std::vector<double> used = lengths.empty() ? rpeLengths(path_m) : lengths;
    const auto rpe =
        used.empty()
            ? pp::Result<ss::RpeResult>::failure("the path is under 1 m (give --rpe-lengths to evaluate it anyway)")
            : ss::relativePoseError(pairs, used);
    std::string ls;
    for (double l : used) ls += (ls.empty() ? "" : ", ") + fmt("%g", l);
    if (rpe) {
      row("RPE translation", fmt("%.2f %%", rpe->translation_percent));
      row("RPE rotation", fmt("%.4f deg/m", rpe->rotation_deg_per_m) + " (" + std::to_string(rpe->segments) +
                              " segments of " + ls + " m)");
    } else {
      row("RPE", "n/a: " + rpe.error());
    }
  }
  const double mean_ms = std::accumulate(ms.begin(), ms.end(), 0.0) / frames;
  row("time per frame mean", fmt("%.1f ms", mean_ms));
  row("time per frame median", fmt("%.1f ms", median(ms)));
  row("time per frame max", fmt("%.1f ms", *std::max_element(ms.begin(), ms.end())));
  row("rate", fmt("%.1f Hz", 1000.0 / mean_ms));
  std::fputs(table.str().c_str(), stdout);

  if (!out.empty()) {
    std::error_code ec;
    fs::create_directories(out, ec);
    if (ec) return cli.fail(out + ": cannot create: " + ec.message(), 1);
    ss::Trajectory truth_used;
    for (std::size_t i = 0; i < pairs.stamps_ns.size(); ++i) truth_used.push_back({pairs.stamps_ns[i], pairs.truth[i]});
    const std::pair<const char*, const ss::Trajectory*> files[] = {
        {"estimate_tum.txt", &estimate}, {"truth_tum.txt", &truth_used}, {"keyframes_tum.txt", &keyframe_poses}};
    for (const auto& [file, trajectory] : files)
      if (const pp::Status s = ss::writeTum(out + "/" + file, *trajectory); !s) return cli.fail(s.error(), 1);
    std::vector<pp::Pose> estimated;
    for (const ss::StampedPose& p : estimate) estimated.push_back(p.pose);
    const std::vector<pp::Pose> shown = se3 ? applyAlignment(estimated, se3->alignment) : estimated;
    const std::string axes = plot_axes != "auto" ? plot_axes : topAxes(name);
    const std::string title = name + (se3 ? fmt(": ATE %.3g m (SE(3))", se3->rmse_m) : std::string(": no alignment")) +
                              ", " + std::to_string(frames) + " frames";
    // Without associated poses (nothing tracked), the whole ground truth still shows the path.
    std::vector<pp::Pose> truth_shown = pairs.truth;
    if (truth_shown.empty())
      for (const ss::StampedPose& p : truth) truth_shown.push_back(p.pose);
    const bool plot = !shown.empty() || !truth_shown.empty();
    if (plot)
      if (const pp::Status s = ss::plotTrajectories(out + "/trajectory.png", truth_shown, shown, title, axes); !s)
        return cli.fail(s.error(), 1);
    std::ofstream summary(out + "/summary.txt");
    if (!(summary << table.str()) || !summary.flush()) return cli.fail(out + "/summary.txt: cannot write", 1);
    std::printf("wrote %s/{estimate_tum,truth_tum,keyframes_tum}.txt, %ssummary.txt\n", out.c_str(),
                plot ? "trajectory.png, " : "");
  }
  return 0;
}
