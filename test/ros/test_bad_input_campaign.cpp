// The bad-input campaign: every perception node is fed malformed and edge-case input on its topics
// (wrong encodings; zero-size, malformed and huge images; NaN or missing camera_info;
// unsynchronised stamps; empty masks; tf missing or far in the past) and must stay alive (the same
// process still answers XML-RPC), say on /rosout (WARN or worse) what was wrong, and give its
// output again when good input returns; a huge image is processed or refused with a message, in
// bounded time. Corrupt or missing model, DEM, database, depot-map and vocabulary files stop a
// node at start-up with exit code 1 and a message naming the file. Cases the other rostests
// already check this way (stereo pairs of two sizes, mono16 and NaN camera_info for the SLAM, ...)
// are not repeated: the README's "Bad-input campaign" lists what runs where.
//
// The nodes' cases run round-robin (one case of each node in turn), so that a node's rate-limited
// log (one line per call site every 5 s) has mostly expired when its next case comes.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <thread>

#include <actionlib/client/simple_action_client.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/master.h>
#include <ros/network.h>
#include <ros/ros.h>
#include <ros/topic.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <rosgraph_msgs/Log.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <xmlrpcpp/XmlRpcClient.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "node_runner.h"
#include "planetary_perception/ServoToTargetAction.h"
#include "planetary_perception/SkylineFix.h"
#include "planetary_perception/TubeLocalization.h"
#include "planetary_perception/common/labels.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/skyline_localization/delineation.h"
#include "planetary_perception/skyline_localization/queries.h"
#include "planetary_perception/world/capture_grid.h"

namespace pp = planetary_perception;
namespace sky = planetary_perception::skyline;
namespace fs = std::filesystem;
using sensor_msgs::CameraInfo;
using sensor_msgs::Image;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kHugePx = 8000;  ///< width of the huge images (their height keeps the camera's aspect)
/// A frame nothing in tf knows.
constexpr const char* kNowhere = "bic_nowhere";

std::string param(const std::string& key) {
  std::string value;
  ros::NodeHandle("~").getParam(key, value);
  return value;
}

/// Polls done() (the callbacks run on the AsyncSpinner) until it holds or timeout_s passes.
bool waitFor(const std::function<bool()>& done, double timeout_s) {
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && !done() && ros::WallTime::now() < until) ros::WallDuration(0.01).sleep();
  return done();
}

/// Stamps 0.2 s apart from the start (a camera's rate; the SLAM needs them increasing).
ros::Time nextStamp() {
  static std::mutex mutex;
  static ros::Time last = ros::Time::now();
  std::lock_guard<std::mutex> lock(mutex);
  return last += ros::Duration(0.2);
}

std_msgs::Header header(const ros::Time& stamp, const std::string& frame) {
  std_msgs::Header h;
  h.stamp = stamp;
  h.frame_id = frame;
  return h;
}

// ---- spoilt messages ---------------------------------------------------------------------------

Image mono16Of(const Image& good) {
  const cv::Mat grey = *pp::glue::toCvImage(good, "mono8");
  cv::Mat wide;
  grey.convertTo(wide, CV_16U, 256);
  return pp::glue::toImageMsg(wide, "mono16", good.header);
}

Image emptyOf(const Image& good) {
  Image m;
  m.header = good.header;
  m.encoding = good.encoding;
  return m;  // 0 x 0, no data
}

Image truncatedOf(const Image& good) {
  Image m = good;
  m.data.resize(m.data.size() / 2);
  return m;
}

/// A bgr8 image whose step is its width: one byte per pixel where three are needed.
Image shortStepOf(const Image& good) {
  Image m = good;
  m.encoding = "bgr8";
  m.step = m.width;
  m.data.assign(static_cast<std::size_t>(m.step) * m.height, 128);
  return m;
}

/// The image resized to kHugePx wide (aspect kept), mono8 unless a mask (nearest neighbour).
Image hugeOf(const Image& good, bool mask = false) {
  const cv::Mat m = *pp::glue::toCvImage(good, mask ? "mono8" : "");
  cv::Mat grey = m;
  if (m.channels() == 3) cv::cvtColor(m, grey, cv::COLOR_BGR2GRAY);
  cv::Mat big;
  const int height = static_cast<int>(std::lround(static_cast<double>(kHugePx) * m.rows / m.cols));
  cv::resize(grey, big, cv::Size(kHugePx, height), 0, 0, mask ? cv::INTER_NEAREST : cv::INTER_LINEAR);
  return pp::glue::toImageMsg(big, "mono8", good.header);
}

/// The calibration of the same camera at kHugePx wide.
CameraInfo hugeOf(const CameraInfo& good) {
  CameraInfo c = good;
  if (good.width == 0) return c;  // no test data: the feed's own expectations fail
  const double s = static_cast<double>(kHugePx) / good.width;
  c.width = kHugePx;
  c.height = static_cast<std::uint32_t>(std::lround(s * good.height));
  for (const int i : {0, 4}) c.K[i] *= s;
  for (const int i : {2, 5}) c.K[i] = (c.K[i] + 0.5) * s - 0.5;
  for (const int i : {0, 3, 5}) c.P[i] *= s;  // P(0,3) = -fx * baseline
  for (const int i : {2, 6}) c.P[i] = (c.P[i] + 0.5) * s - 0.5;
  return c;
}

std::string hugeSize(const CameraInfo& good) {
  const CameraInfo c = hugeOf(good);
  return std::to_string(c.width) + "x" + std::to_string(c.height);
}

CameraInfo nanOf(const CameraInfo& good) {
  CameraInfo c = good;
  c.K[0] = c.P[0] = std::numeric_limits<double>::quiet_NaN();
  return c;
}

/// What an unset camera_info looks like: all zero.
CameraInfo missingOf(const CameraInfo& good) {
  CameraInfo c;
  c.header = good.header;
  return c;
}

// ---- what the nodes say and whether they live --------------------------------------------------

/// Every /rosout line since the start.
class Rosout {
 public:
  Rosout() : sub_(ros::NodeHandle().subscribe("/rosout", 2000, &Rosout::onLog, this)) {}

  std::size_t mark() {
    std::lock_guard<std::mutex> lock(mutex_);
    return lines_.size();
  }
  /// The first WARN, ERROR or FATAL line of node since mark that holds every word; "" if none.
  std::string find(const std::string& node, std::size_t mark, const std::vector<std::string>& words) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (std::size_t i = mark; i < lines_.size(); ++i) {
      const auto& l = lines_[i];
      if (l.name != node || l.level < rosgraph_msgs::Log::WARN) continue;
      if (std::all_of(words.begin(), words.end(),
                      [&](const std::string& w) { return l.msg.find(w) != std::string::npos; }))
        return l.msg;
    }
    return "";
  }
  /// What node said since mark, for failure messages.
  std::string since(const std::string& node, std::size_t mark) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::string s;
    for (std::size_t i = mark; i < lines_.size(); ++i)
      if (lines_[i].name == node) s += "  " + lines_[i].msg.substr(0, 400) + "\n";
    return s.empty() ? "  (nothing)\n" : s;
  }

 private:
  void onLog(const rosgraph_msgs::LogConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    lines_.push_back(*m);
  }
  std::mutex mutex_;
  std::vector<rosgraph_msgs::Log> lines_;
  ros::Subscriber sub_;
};

/// The process id the node gives over XML-RPC at the URI the master has for it; -1 when the master
/// does not know it or nothing answers there (the node died).
int pidOf(const std::string& node) {
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  args[1] = node;
  if (!ros::master::execute("lookupNode", args, result, payload, false)) return -1;
  std::string host;
  std::uint32_t port = 0;
  if (!ros::network::splitURI(static_cast<std::string>(payload), host, port)) return -1;
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue request, response;
  request[0] = ros::this_node::getName();
  if (!client.execute("getPid", request, response) || client.isFault() ||
      response.getType() != XmlRpc::XmlRpcValue::TypeArray || response.size() != 3 ||
      static_cast<int>(response[0]) != 1)
    return -1;
  return static_cast<int>(response[2]);
}

/// Messages of a topic by stamp.
template <typename M>
class ByStamp {
 public:
  explicit ByStamp(const std::string& topic)
      : sub_(ros::NodeHandle().subscribe<M>(topic, 20, [this](const boost::shared_ptr<const M>& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          received_[m->header.stamp] = m;
        })) {}
  /// The message of that stamp, waiting at most timeout_s.
  boost::shared_ptr<const M> at(const ros::Time& stamp, double timeout_s) {
    boost::shared_ptr<const M> m;
    waitFor(
        [&] {
          std::lock_guard<std::mutex> lock(mutex_);
          const auto it = received_.find(stamp);
          if (it != received_.end()) m = it->second;
          return m != nullptr;
        },
        timeout_s);
    return m;
  }
  const ros::Subscriber& subscriber() const { return sub_; }

 private:
  std::mutex mutex_;
  std::map<ros::Time, boost::shared_ptr<const M>> received_;
  ros::Subscriber sub_;
};

// ---- the campaign ------------------------------------------------------------------------------

/// One bad input: sent (again every resend_s, with new stamps, until the node reports it), and the
/// words the node's WARN or ERROR must hold. processed, when set, is the other acceptable outcome
/// (a huge image the node handles): what came out, "" until it did.
struct Case {
  Case(std::string name_, std::vector<std::string> words_, std::function<void()> send_, double resend_s_ = 1.0,
       double timeout_s_ = 20, std::function<void()> prepare_ = {}, std::function<std::string()> processed_ = {})
      : name(std::move(name_)),
        words(std::move(words_)),
        send(std::move(send_)),
        resend_s(resend_s_),
        timeout_s(timeout_s_),
        prepare(std::move(prepare_)),
        processed(std::move(processed_)) {}
  std::string name;
  std::vector<std::string> words;
  std::function<void()> send;
  double resend_s;  ///< 0: sent once
  double timeout_s;
  std::function<void()> prepare;           ///< once, before the first send
  std::function<std::string()> processed;  ///< optional
};

/// A node under test: its cases, and good input that must give output again after each.
struct NodeUnderTest {
  std::string name;  ///< as the master knows it
  std::vector<Case> cases;
  std::function<bool()> recover;
  int pid = -1;
  bool dead = false;
};

struct Outcome {
  std::string node, name, result;
  bool ok = false;
};

Outcome runCase(NodeUnderTest& n, const Case& c, Rosout& rosout) {
  Outcome o{n.name, c.name, "", false};
  if (n.dead) {
    o.result = "skipped: the node died earlier";
    return o;
  }
  const std::size_t mark = rosout.mark();
  const ros::WallTime start = ros::WallTime::now();
  const auto elapsed = [&] { return (ros::WallTime::now() - start).toSec(); };
  if (c.prepare) c.prepare();
  std::string line;
  std::string processed;
  const auto answered = [&] {
    line = rosout.find(n.name, mark, c.words);
    if (c.processed) processed = c.processed();
    return !line.empty() || !processed.empty();
  };
  do {
    c.send();
    if (waitFor(answered, c.resend_s > 0 ? c.resend_s : c.timeout_s - elapsed())) break;
  } while (c.resend_s > 0 && elapsed() < c.timeout_s);
  const double reported_s = elapsed();
  char head[64];
  std::snprintf(head, sizeof head, "%s in %.1f s", processed.empty() ? "reported" : "processed", reported_s);
  const bool answered_ok = !line.empty() || !processed.empty();
  EXPECT_TRUE(answered_ok) << n.name << ", " << c.name << ": no WARN or ERROR holding every one of the words within "
                           << c.timeout_s << " s; the node said:\n"
                           << rosout.since(n.name, mark);
  if (!answered_ok)
    o.result = "NOT REPORTED";
  else
    o.result = std::string(head) + ": " + (line.empty() ? processed : "\"" + line.substr(0, 300) + "\"");

  const int pid = pidOf(n.name);
  EXPECT_EQ(pid, n.pid) << n.name << " died or restarted at case '" << c.name << "'; it said:\n"
                        << rosout.since(n.name, mark);
  if (pid != n.pid) {
    n.dead = true;
    o.result += "; DIED";
    return o;
  }
  const ros::WallTime recovering = ros::WallTime::now();
  const bool recovered = n.recover();
  EXPECT_TRUE(recovered) << n.name << ": no output for good input after case '" << c.name << "'; it said:\n"
                         << rosout.since(n.name, mark);
  char tail[64];
  std::snprintf(tail, sizeof tail, "; %s in %.1f s", recovered ? "recovered" : "NOT RECOVERED",
                (ros::WallTime::now() - recovering).toSec());
  o.result += tail;
  o.ok = answered_ok && recovered;
  return o;
}

// ---- segmentation ------------------------------------------------------------------------------

class SegmentationFeed {
 public:
  SegmentationFeed() : labels_("bic/labels") {
    pub_ = ros::NodeHandle().advertise<Image>("bic/image", 2);
    const std::string file = param("test_data") + "/depot/sparse/sparse_d100_a090_h160_east_grasshopper/left.png";
    const cv::Mat image = cv::imread(file, cv::IMREAD_COLOR);
    EXPECT_FALSE(image.empty()) << file;
    good_ = pp::glue::toImageMsg(image, "bgr8", header({}, "bic_camera"));
    // The node subscribes its input only while an output has subscribers.
    waitFor([this] { return pub_.getNumSubscribers() > 0; }, 30);
  }
  Image good(const ros::Time& stamp) const {
    Image m = good_;
    m.header.stamp = stamp;
    return m;
  }
  void publish(const Image& m) { pub_.publish(m); }
  sensor_msgs::ImageConstPtr labels(const ros::Time& stamp, double timeout_s) { return labels_.at(stamp, timeout_s); }
  bool recover() {
    for (int attempt = 0; attempt < 10; ++attempt) {
      const ros::Time stamp = nextStamp();
      publish(good(stamp));
      if (labels(stamp, 2.0)) return true;
    }
    return false;
  }

 private:
  ros::Publisher pub_;
  ByStamp<Image> labels_;
  Image good_;
};

NodeUnderTest segmentationCampaign() {
  auto feed = std::make_shared<SegmentationFeed>();
  auto huge_stamp = std::make_shared<ros::Time>();
  const auto spoilt = [feed](std::function<Image(const Image&)> spoil) {
    return [feed, spoil] { feed->publish(spoil(feed->good(nextStamp()))); };
  };
  NodeUnderTest n;
  n.name = "/bic/segmentation";
  n.recover = [feed] { return feed->recover(); };
  n.cases = {
      {"wrong encoding (mono16)", {"/bic/image", "encoding 'mono16' is not supported"}, spoilt(mono16Of)},
      {"zero-size image", {"/bic/image", "empty"}, spoilt(emptyOf)},
      {"malformed image (half its data)", {"/bic/image", "bytes"}, spoilt(truncatedOf)},
      {"malformed image (step too short for bgr8)", {"/bic/image", "step < width"}, spoilt(shortStepOf)},
      {"huge image (8000 px wide)",
       {"/bic/image", "8000x"},
       [feed, huge_stamp] { feed->publish(hugeOf(feed->good(*huge_stamp = nextStamp()))); },
       0,
       60,
       {},
       [feed, huge_stamp] {
         const auto l = feed->labels(*huge_stamp, 0);
         return l ? "labels of " + std::to_string(l->width) + "x" + std::to_string(l->height) : "";
       }},
  };
  return n;
}

// ---- tube_localization -------------------------------------------------------------------------

struct TubeInput {
  Image left, right, mask_left, mask_right;
  CameraInfo info_left, info_right;
};

class TubeFeed {
 public:
  TubeFeed() : results_("tube_localization/result") {
    auto ds = pp::world::loadCaptureDataset(param("test_data") + "/tube_depot/captures");
    EXPECT_TRUE(ds.ok()) << ds.error();
    for (const auto& c : ds ? ds->captures : std::vector<pp::world::Capture>())
      if (c.id == "dense_d100_a080_h160_all_grasshopper") {
        const auto image = [&](const std::string& f, int flags) { return cv::imread(ds->path(f), flags); };
        const cv::Mat left = image(c.left, cv::IMREAD_UNCHANGED), right = image(c.right, cv::IMREAD_UNCHANGED);
        const auto enc = [](const cv::Mat& m) { return m.channels() == 1 ? "mono8" : "bgr8"; };
        const std_msgs::Header hl = header({}, "bic_tube_left"), hr = header({}, "bic_tube_right");
        good_.left = pp::glue::toImageMsg(left, enc(left), hl);
        good_.right = pp::glue::toImageMsg(right, enc(right), hr);
        good_.mask_left =
            pp::glue::toImageMsg(image(c.labels_left, cv::IMREAD_GRAYSCALE) == pp::labels::kRock, "mono8", hl);
        good_.mask_right =
            pp::glue::toImageMsg(image(c.labels_right, cv::IMREAD_GRAYSCALE) == pp::labels::kRock, "mono8", hr);
        good_.info_left = pp::glue::toCameraInfoMsg(ds->rigs.at(c.rig).left, hl);
        good_.info_right = pp::glue::toCameraInfoMsg(ds->rigs.at(c.rig).right, hr);
      }
    EXPECT_FALSE(good_.left.data.empty()) << "no capture dense_d100_a080_h160_all_grasshopper";
    ros::NodeHandle nh;
    for (const char* side : {"left", "right"}) {
      const std::string ns = std::string("bic/tube/") + side;
      images_.push_back(nh.advertise<Image>(ns + "/image_rect", 2));
      infos_.push_back(nh.advertise<CameraInfo>(ns + "/camera_info", 2));
      masks_.push_back(nh.advertise<Image>(ns + "/mask_rock", 2));
    }
    waitFor([this] { return masks_[1].getNumSubscribers() > 0 && results_.subscriber().getNumPublishers() > 0; }, 30);
  }
  TubeInput good(const ros::Time& stamp) const {
    TubeInput in = good_;
    for (auto* h : {&in.left.header, &in.right.header, &in.mask_left.header, &in.mask_right.header,
                    &in.info_left.header, &in.info_right.header})
      h->stamp = stamp;
    return in;
  }
  void publish(const TubeInput& in) {
    masks_[0].publish(in.mask_left);
    masks_[1].publish(in.mask_right);
    infos_[0].publish(in.info_left);
    infos_[1].publish(in.info_right);
    images_[0].publish(in.left);
    images_[1].publish(in.right);
  }
  planetary_perception::TubeLocalizationConstPtr result(const ros::Time& stamp, double timeout_s) {
    return results_.at(stamp, timeout_s);
  }
  bool recover() {
    for (int attempt = 0; attempt < 3; ++attempt) {
      const ros::Time stamp = nextStamp();
      publish(good(stamp));
      if (const auto r = result(stamp, 20)) return r->status == r->SUCCESS;
    }
    return false;
  }
  const TubeInput& goodInput() const { return good_; }

 private:
  TubeInput good_;
  std::vector<ros::Publisher> images_, infos_, masks_;
  ByStamp<planetary_perception::TubeLocalization> results_;
};

NodeUnderTest tubeCampaign() {
  auto feed = std::make_shared<TubeFeed>();
  const auto spoilt = [feed](std::function<void(TubeInput&)> spoil) {
    return [feed, spoil] {
      TubeInput in = feed->good(nextStamp());
      spoil(in);
      feed->publish(in);
    };
  };
  const std::string huge = hugeSize(feed->goodInput().info_left);
  NodeUnderTest n;
  n.name = "/tube_localization";
  n.recover = [feed] { return feed->recover(); };
  n.cases = {
      {"wrong encoding (mono16)",
       {"/bic/tube/left/image_rect", "encoding 'mono16' is not supported"},
       spoilt([](TubeInput& in) { in.left = mono16Of(in.left); })},
      {"zero-size image", {"/bic/tube/left/image_rect", "empty"}, spoilt([](TubeInput& in) {
         in.left = emptyOf(in.left);
       })},
      {"malformed image (half its data)", {"/bic/tube/right/image_rect", "bytes"}, spoilt([](TubeInput& in) {
         in.right = truncatedOf(in.right);
       })},
      {"huge pair (8000 px wide, with its camera_info and masks)",
       {huge, "max_image_px"},
       spoilt([](TubeInput& in) {
         in.left = hugeOf(in.left), in.right = hugeOf(in.right);
         in.mask_left = hugeOf(in.mask_left, true), in.mask_right = hugeOf(in.mask_right, true);
         in.info_left = hugeOf(in.info_left), in.info_right = hugeOf(in.info_right);
       }),
       0,
       60},
      {"NaN camera_info", {"/bic/tube/left/camera_info", "finite"}, spoilt([](TubeInput& in) {
         in.info_left = nanOf(in.info_left);
       })},
      {"missing camera_info (all zero)", {"/bic/tube/left/camera_info", "not positive"}, spoilt([](TubeInput& in) {
         in.info_left = missingOf(in.info_left), in.info_right = missingOf(in.info_right);
       })},
      {"unsynchronised stamps (right image 0.5 s late)",
       {"/bic/tube/left/image_rect", "since the last synchronised pair"},
       spoilt([](TubeInput& in) { in.right.header.stamp += ros::Duration(0.5); }),
       0.2},
      {"empty rock masks (no rock pixel)", {"rock mask", "no rock"}, spoilt([](TubeInput& in) {
         std::fill(in.mask_left.data.begin(), in.mask_left.data.end(), 0);
         std::fill(in.mask_right.data.begin(), in.mask_right.data.end(), 0);
       })},
      {"zero-size rock mask", {"rock mask", "empty"}, spoilt([](TubeInput& in) {
         in.mask_left = emptyOf(in.mask_left);
       })},
  };
  return n;
}

// ---- skyline_localization ----------------------------------------------------------------------

constexpr const char* kSkyFrame = "bic_sky_optical";
constexpr const char* kSkyStaleFrame = "bic_sky_stale";

struct SkyInput {
  Image image, mask;
  CameraInfo info;
};

class SkylineFeed {
 public:
  SkylineFeed() : fixes_("skyline_localization/fix") {
    auto set = sky::loadQuerySet(param("test_data") + "/skyline/queries");
    EXPECT_TRUE(set.ok()) << set.error();
    if (!set) return;
    const sky::Query& q = set->queries.at(0);
    const cv::Mat image = cv::imread(q.image, cv::IMREAD_UNCHANGED);
    good_.image = pp::glue::toImageMsg(image, image.channels() == 1 ? "mono8" : "bgr8", header({}, kSkyFrame));
    good_.mask = pp::glue::toImageMsg(cv::imread(q.sky_mask, cv::IMREAD_GRAYSCALE), "mono8", header({}, kSkyFrame));
    good_.info = pp::glue::toCameraInfoMsg(set->camera_info, header({}, kSkyFrame));
    // The query's pitch and roll (its yaw is the match's to find).
    T_gravity_optical_ =
        pp::makePose(sky::levelledFromOptical(q.pitch_deg * kDeg, q.roll_deg * kDeg), Eigen::Vector3d(0, 0, 1.5));
    statics_.sendTransform(pp::glue::toTransformStamped(T_gravity_optical_, "bic_gravity", kSkyFrame, ros::Time(0)));
    ros::NodeHandle nh;
    image_ = nh.advertise<Image>("bic/sky/image", 2);
    mask_ = nh.advertise<Image>("bic/sky/sky_mask", 2);
    info_ = nh.advertise<CameraInfo>("bic/sky/camera_info", 2);
    waitFor([this] { return info_.getNumSubscribers() > 0 && fixes_.subscriber().getNumPublishers() > 0; }, 60);
  }
  SkyInput good(const ros::Time& stamp, const std::string& frame = kSkyFrame) const {
    SkyInput in = good_;
    for (auto* h : {&in.image.header, &in.mask.header, &in.info.header}) *h = header(stamp, frame);
    return in;
  }
  void publish(const SkyInput& in) {
    mask_.publish(in.mask);
    info_.publish(in.info);
    image_.publish(in.image);
  }
  /// The orientation of kSkyStaleFrame, on /tf, long before stamp.
  void publishStaleTf(const ros::Time& stamp) {
    dynamic_.sendTransform(
        pp::glue::toTransformStamped(T_gravity_optical_, "bic_gravity", kSkyStaleFrame, stamp - ros::Duration(1000)));
  }
  planetary_perception::SkylineFixConstPtr fix(const ros::Time& stamp, double timeout_s) {
    return fixes_.at(stamp, timeout_s);
  }
  /// Good sets until one is localized (the synchroniser may drop the first after a bad case).
  bool recover() {
    for (int attempt = 0; attempt < 15; ++attempt) {
      const ros::Time stamp = nextStamp();
      publish(good(stamp));
      if (const auto f = fix(stamp, 2)) return f->accepted;
    }
    return false;
  }
  const SkyInput& goodInput() const { return good_; }

 private:
  SkyInput good_;
  pp::Pose T_gravity_optical_ = pp::Pose::Identity();
  ros::Publisher image_, mask_, info_;
  ByStamp<planetary_perception::SkylineFix> fixes_;
  tf2_ros::StaticTransformBroadcaster statics_;
  tf2_ros::TransformBroadcaster dynamic_;
};

NodeUnderTest skylineCampaign() {
  auto feed = std::make_shared<SkylineFeed>();
  auto huge_stamp = std::make_shared<ros::Time>();
  const auto spoilt = [feed](std::function<void(SkyInput&)> spoil) {
    return [feed, spoil] {
      SkyInput in = feed->good(nextStamp());
      spoil(in);
      feed->publish(in);
    };
  };
  NodeUnderTest n;
  n.name = "/skyline_localization";
  n.recover = [feed] { return feed->recover(); };
  n.cases = {
      {"wrong encoding (mono16)", {"/bic/sky/image", "encoding 'mono16' is not supported"}, spoilt([](SkyInput& in) {
         in.image = mono16Of(in.image);
       })},
      {"zero-size image", {"/bic/sky/image", "empty"}, spoilt([](SkyInput& in) { in.image = emptyOf(in.image); })},
      {"malformed image (half its data)", {"/bic/sky/image", "bytes"}, spoilt([](SkyInput& in) {
         in.image = truncatedOf(in.image);
       })},
      {"huge image (8000 px wide, with its mask and camera_info)",
       {"/bic/sky/image", hugeSize(feed->goodInput().info)},
       [feed, huge_stamp] {
         SkyInput in = feed->good(*huge_stamp = nextStamp());
         in.image = hugeOf(in.image), in.mask = hugeOf(in.mask, true), in.info = hugeOf(in.info);
         feed->publish(in);
       },
       0,
       60,
       {},
       [feed, huge_stamp] {
         const auto f = feed->fix(*huge_stamp, 0);
         return f ? "a fix: " + f->message : "";
       }},
      {"NaN camera_info", {"/bic/sky/camera_info", "finite"}, spoilt([](SkyInput& in) { in.info = nanOf(in.info); })},
      {"missing camera_info (all zero)", {"/bic/sky/camera_info", "not positive"}, spoilt([](SkyInput& in) {
         in.info = missingOf(in.info);
       })},
      {"empty sky mask (no sky pixel)", {"/bic/sky/sky_mask", "no sky"}, spoilt([](SkyInput& in) {
         std::fill(in.mask.data.begin(), in.mask.data.end(), 0);
       })},
      {"zero-size sky mask", {"/bic/sky/sky_mask", "empty"}, spoilt([](SkyInput& in) { in.mask = emptyOf(in.mask); })},
      {"unsynchronised stamps (mask 1 s early)",
       {"/bic/sky/image", "since the last synchronised set"},
       spoilt([](SkyInput& in) { in.mask.header.stamp -= ros::Duration(1.0); }),
       0.2},
      {"tf missing (image in a frame tf does not know)",
       {"no orientation", kNowhere},
       [feed] { feed->publish(feed->good(nextStamp(), kNowhere)); }},
      {"tf far in the past (the orientation 1000 s older than the image)",
       {"no orientation", kSkyStaleFrame, "extrapolation"},
       [feed] {
         const ros::Time stamp = nextStamp();
         feed->publishStaleTf(stamp);
         feed->publish(feed->good(stamp, kSkyStaleFrame));
       }},
  };
  return n;
}

// ---- toolpoint_servo ---------------------------------------------------------------------------

using ServoClient = actionlib::SimpleActionClient<pp::ServoToTargetAction>;

/// Relays the simulated arm's toolpoint camera to the servo at 10 Hz, stamped now, spoilt as told.
class ServoFeed {
 public:
  enum class Tool { kGood, kNanInfo, kMono16, kEmpty, kOld, kFuture, kNoTf };

  ServoFeed() : client_("toolpoint_servo/servo_to_target", true) {
    ros::NodeHandle nh;
    image_sub_ = nh.subscribe<Image>("toolpoint_camera/image_raw", 1, [this](const sensor_msgs::ImageConstPtr& m) {
      std::lock_guard<std::mutex> lock(mutex_);
      image_ = m;
    });
    info_sub_ =
        nh.subscribe<CameraInfo>("toolpoint_camera/camera_info", 1, [this](const sensor_msgs::CameraInfoConstPtr& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          info_ = m;
        });
    image_pub_ = nh.advertise<Image>("bic/tool/image_raw", 1);
    info_pub_ = nh.advertise<CameraInfo>("bic/tool/camera_info", 1);
    const auto context = ros::topic::waitForMessage<Image>("mast_camera/image_raw", ros::Duration(60));
    const auto context_info = ros::topic::waitForMessage<CameraInfo>("mast_camera/camera_info", ros::Duration(10));
    EXPECT_TRUE(context && context_info) << "no context image from the simulated arm";
    if (context) context_ = *context;
    if (context_info) context_info_ = *context_info;
    EXPECT_TRUE(client_.waitForServer(ros::Duration(60)));
    relay_ = std::thread([this] { relay(); });
  }
  ~ServoFeed() {
    stop_ = true;
    relay_.join();
  }

  /// A good goal: the region of toolpoint_servo.test from the arm's start pose, one registration.
  pp::ServoToTargetGoal goal() const {
    pp::ServoToTargetGoal g;
    g.context_image = context_;
    g.context_camera_info = context_info_;
    g.roi.x_offset = 344, g.roi.y_offset = 268, g.roi.width = 192, g.roi.height = 144;
    g.max_iterations = 1;
    return g;
  }

  /// Spoils the relayed camera and waits until a few such images went out.
  void spoil(Tool tool) {
    const long sent = relayed_;
    tool_ = tool;
    waitFor([&] { return relayed_ >= sent + 3; }, 5);
  }

  /// The result of the goal (empty when none within timeout_s).
  std::optional<pp::ServoToTargetResult> run(const pp::ServoToTargetGoal& goal, double timeout_s = 60) {
    client_.sendGoal(goal);
    if (!client_.waitForResult(ros::Duration(timeout_s)) || !client_.getResult()) {
      client_.cancelGoal();
      return std::nullopt;
    }
    return *client_.getResult();
  }

  /// A good goal gives one successful registration.
  bool recover() {
    spoil(Tool::kGood);
    const auto r = run(goal());
    return r && r->iterations == 1 && r->final_registration.status == pp::Registration2D::SUCCESS;
  }

 private:
  void relay() {
    while (!stop_ && ros::ok()) {
      sensor_msgs::ImageConstPtr image;
      sensor_msgs::CameraInfoConstPtr info;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        image = image_, info = info_;
      }
      if (image && info) {
        Image m = *image;
        CameraInfo c = *info;
        m.header.stamp = c.header.stamp = ros::Time::now();
        const Tool tool = tool_;
        if (tool == Tool::kNanInfo) c = nanOf(c);
        if (tool == Tool::kMono16) m = mono16Of(m);
        if (tool == Tool::kEmpty) m = emptyOf(m);
        if (tool == Tool::kOld) m.header.stamp -= ros::Duration(10);
        if (tool == Tool::kFuture) m.header.stamp += ros::Duration(1000);
        if (tool == Tool::kNoTf) m.header.frame_id = c.header.frame_id = kNowhere;
        info_pub_.publish(c);
        image_pub_.publish(m);
        ++relayed_;
      }
      ros::WallDuration(0.1).sleep();
    }
  }

  ServoClient client_;
  ros::Subscriber image_sub_, info_sub_;
  ros::Publisher image_pub_, info_pub_;
  Image context_;
  CameraInfo context_info_;
  std::mutex mutex_;
  sensor_msgs::ImageConstPtr image_;
  sensor_msgs::CameraInfoConstPtr info_;
  std::atomic<Tool> tool_{Tool::kGood};
  std::atomic<long> relayed_{0};
  std::atomic<bool> stop_{false};
  std::thread relay_;
};

NodeUnderTest servoCampaign() {
  auto feed = std::make_shared<ServoFeed>();
  auto huge_result = std::make_shared<std::optional<pp::ServoToTargetResult>>();
  // A goal made bad, or a good goal with the toolpoint camera spoilt.
  const auto goal = [feed](std::function<void(pp::ServoToTargetGoal&)> spoil,
                           ServoFeed::Tool tool = ServoFeed::Tool::kGood) {
    return [feed, spoil, tool] {
      feed->spoil(tool);
      pp::ServoToTargetGoal g = feed->goal();
      if (spoil) spoil(g);
      feed->run(g);
    };
  };
  // Each send runs a goal to its end; sent again while the node still reports nothing (it may have
  // taken the good camera_info relayed before the spoilt one).
  const auto send = [](std::vector<std::string> words, std::function<void()> f, const std::string& name) {
    return Case{name, std::move(words), std::move(f), 0.5, 60};
  };
  NodeUnderTest n;
  n.name = "/toolpoint_servo";
  n.recover = [feed] { return feed->recover(); };
  const auto none = std::function<void(pp::ServoToTargetGoal&)>();
  const sensor_msgs::CameraInfo context_info = feed->goal().context_camera_info;
  n.cases = {
      send({"goal context_image", "empty"}, goal([](auto& g) { g.context_image = emptyOf(g.context_image); }),
           "zero-size context image"),
      send({"goal context_image", "bytes"}, goal([](auto& g) { g.context_image = truncatedOf(g.context_image); }),
           "malformed context image (half its data)"),
      send({"goal context_camera_info", "finite"},
           goal([](auto& g) { g.context_camera_info = nanOf(g.context_camera_info); }), "NaN context camera_info"),
      send({"goal context_camera_info", "not positive"},
           goal([](auto& g) { g.context_camera_info = missingOf(g.context_camera_info); }),
           "missing context camera_info (all zero)"),
      send({"goal target pixel (nan, nan)"}, goal([](auto& g) {
             g.roi = sensor_msgs::RegionOfInterest();
             g.target_u_px = g.target_v_px = std::numeric_limits<double>::quiet_NaN();
           }),
           "NaN target pixel"),
      send({"goal context_distance_m", "nan"},
           goal([](auto& g) { g.context_distance_m = std::numeric_limits<double>::quiet_NaN(); }), "NaN distance"),
      Case{"huge context image (8000 px wide, with its camera_info)",
           {"context_image", hugeSize(context_info)},
           [feed, huge_result] {
             feed->spoil(ServoFeed::Tool::kGood);
             pp::ServoToTargetGoal g = feed->goal();
             const double s = static_cast<double>(kHugePx) / g.context_image.width;
             g.context_image = hugeOf(g.context_image);
             g.context_camera_info = hugeOf(g.context_camera_info);
             for (auto* v : {&g.roi.x_offset, &g.roi.y_offset, &g.roi.width, &g.roi.height})
               *v = static_cast<std::uint32_t>(std::lround(s * *v));
             *huge_result = feed->run(g, 60);
           },
           0,
           60,
           {},
           [huge_result] {
             const auto& r = *huge_result;
             return r && r->final_registration.status == pp::Registration2D::SUCCESS
                        ? "registered (" + std::to_string(r->final_registration.inliers) + " inliers): " + r->message
                        : "";
           }},
      send({"camera_info on /bic/tool/camera_info", "finite"}, goal(none, ServoFeed::Tool::kNanInfo),
           "NaN toolpoint camera_info"),
      send({"toolpoint image on /bic/tool/image_raw", "encoding 'mono16' is not supported"},
           goal(none, ServoFeed::Tool::kMono16), "wrong encoding of the toolpoint image (mono16)"),
      send({"toolpoint image on /bic/tool/image_raw", "empty"}, goal(none, ServoFeed::Tool::kEmpty),
           "zero-size toolpoint image"),
      send({"no toolpoint image on /bic/tool/image_raw stamped after"}, goal(none, ServoFeed::Tool::kOld),
           "unsynchronised stamps (toolpoint images 10 s old)"),
      send({"no transform", kNowhere}, goal(none, ServoFeed::Tool::kNoTf),
           "tf missing (toolpoint camera in a frame tf does not know)"),
      send({"cannot place the setpoint", "extrapolation"},
           goal([](auto& g) { g.max_iterations = 3; }, ServoFeed::Tool::kFuture),
           "tf far in the past (the arm's tf 1000 s older than the toolpoint image)"),
  };
  return n;
}

// ---- stereo_slam -------------------------------------------------------------------------------

constexpr const char* kSlamFrame = "bic_camera";
constexpr const char* kSlamStaleFrame = "bic_stale_camera";

struct SlamInput {
  Image left, right;
  CameraInfo info_left, info_right;
};

class SlamFeed {
 public:
  SlamFeed() : odometry_("stereo_slam/odometry") {
    rosbag::Bag bag(param("test_data") + "/slam_sequence/sequence.bag", rosbag::bagmode::Read);
    std::map<ros::Time, SlamInput> frames;
    for (const rosbag::MessageInstance& m : rosbag::View(bag)) {
      const std::string& topic = m.getTopic();
      if (topic == "/fetch_camera/left/image_rect") frames[m.getTime()].left = *m.instantiate<Image>();
      if (topic == "/fetch_camera/right/image_rect") frames[m.getTime()].right = *m.instantiate<Image>();
      if (topic == "/fetch_camera/left/camera_info") frames[m.getTime()].info_left = *m.instantiate<CameraInfo>();
      if (topic == "/fetch_camera/right/camera_info") frames[m.getTime()].info_right = *m.instantiate<CameraInfo>();
    }
    for (auto& [t, f] : frames)
      if (!f.left.data.empty() && !f.right.data.empty() && f.info_left.width > 0 && f.info_right.width > 0)
        frames_.push_back(f);
    EXPECT_GE(frames_.size(), 30u);
    // The camera 1.5 m above the base, looking forward (optical z along the base's x).
    Eigen::Matrix3d R;
    R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    T_base_camera_ = pp::makePose(R, Eigen::Vector3d(0, 0, 1.5));
    statics_.sendTransform(pp::glue::toTransformStamped(T_base_camera_, "bic_base", kSlamFrame, ros::Time(0)));
    ros::NodeHandle nh;
    for (const char* side : {"left", "right"}) {
      images_.push_back(nh.advertise<Image>(std::string("bic/slam/") + side + "/image_rect", 5));
      infos_.push_back(nh.advertise<CameraInfo>(std::string("bic/slam/") + side + "/camera_info", 5));
    }
    waitFor([this] { return infos_[1].getNumSubscribers() > 0 && odometry_.subscriber().getNumPublishers() > 0; }, 30);
  }
  /// The current frame of the sequence at stamp, in frame.
  SlamInput current(const ros::Time& stamp, const std::string& frame = kSlamFrame) const {
    if (frames_.empty()) return {};  // no bag: the constructor's expectation failed
    SlamInput in = frames_.at(next_ % frames_.size());
    in.left.header = in.info_left.header = header(stamp, frame);
    in.right.header = in.info_right.header = header(stamp, frame + std::string("_right"));
    return in;
  }
  void publish(const SlamInput& in) {
    infos_[0].publish(in.info_left);
    infos_[1].publish(in.info_right);
    images_[0].publish(in.left);
    images_[1].publish(in.right);
  }
  /// The mounting of kSlamStaleFrame, on /tf, long before stamp.
  void publishStaleTf(const ros::Time& stamp) {
    dynamic_.sendTransform(
        pp::glue::toTransformStamped(T_base_camera_, "bic_base", kSlamStaleFrame, stamp - ros::Duration(1000)));
  }
  bool reset() {
    std_srvs::Trigger srv;
    return ros::service::waitForService("stereo_slam/reset", ros::Duration(10)) &&
           ros::service::call("stereo_slam/reset", srv) && srv.response.success;
  }
  /// Three good pairs of the sequence: odometry at the last.
  bool recover() {
    ros::Time stamp;
    for (int i = 0; i < 3; ++i, ++next_) publish(current(stamp = nextStamp()));
    return odometry_.at(stamp, 30) != nullptr;
  }
  const SlamInput& first() const { return frames_.front(); }

 private:
  std::vector<SlamInput> frames_;
  std::size_t next_ = 0;
  pp::Pose T_base_camera_ = pp::Pose::Identity();
  std::vector<ros::Publisher> images_, infos_;
  ByStamp<nav_msgs::Odometry> odometry_;
  tf2_ros::StaticTransformBroadcaster statics_;
  tf2_ros::TransformBroadcaster dynamic_;
};

NodeUnderTest slamCampaign() {
  auto feed = std::make_shared<SlamFeed>();
  const auto spoilt = [feed](std::function<void(SlamInput&)> spoil) {
    return [feed, spoil] {
      SlamInput in = feed->current(nextStamp());
      spoil(in);
      feed->publish(in);
    };
  };
  const auto reset = [feed] { EXPECT_TRUE(feed->reset()) << "stereo_slam/reset failed"; };
  NodeUnderTest n;
  n.name = "/stereo_slam";
  n.recover = [feed] { return feed->recover(); };
  n.cases = {
      {"zero-size image", {"/bic/slam/left/image_rect", "empty"}, spoilt([](SlamInput& in) {
         in.left = emptyOf(in.left);
       })},
      {"malformed image (half its data)", {"/bic/slam/right/image_rect", "bytes"}, spoilt([](SlamInput& in) {
         in.right = truncatedOf(in.right);
       })},
      {"missing camera_info (all zero)", {"/bic/slam/left/camera_info", "not positive"}, spoilt([](SlamInput& in) {
         in.info_left = missingOf(in.info_left);
       })},
      {"huge pair on a new map (8000 px wide, with its camera_info)",
       {hugeSize(feed->first().info_left), "max_image_px"},
       spoilt([](SlamInput& in) {
         in.left = hugeOf(in.left), in.right = hugeOf(in.right);
         in.info_left = hugeOf(in.info_left), in.info_right = hugeOf(in.info_right);
       }),
       0,
       60,
       reset},
      {"tf missing on a new map (left image in a frame tf does not know)",
       {"bic_base -> " + std::string(kNowhere)},
       [feed] { feed->publish(feed->current(nextStamp(), kNowhere)); },
       1.0,
       20,
       reset},
      {"tf far in the past (the mounting 1000 s older than the pair)",
       {kSlamStaleFrame, "extrapolation"},
       [feed] {
         const ros::Time stamp = nextStamp();
         feed->publishStaleTf(stamp);
         feed->publish(feed->current(stamp, kSlamStaleFrame));
       }},
  };
  return n;
}

}  // namespace

TEST(BadInputCampaign, EveryNodeSurvivesSaysWhatWasWrongAndRecovers) {
  Rosout rosout;
  std::vector<NodeUnderTest> nodes;
  nodes.push_back(segmentationCampaign());
  nodes.push_back(tubeCampaign());
  nodes.push_back(skylineCampaign());
  nodes.push_back(servoCampaign());
  nodes.push_back(slamCampaign());
  std::size_t rounds = 0;
  for (auto& n : nodes) {
    n.pid = pidOf(n.name);
    ASSERT_GT(n.pid, 0) << n.name << " is not running";
    // Good input works before anything bad comes.
    ASSERT_TRUE(n.recover()) << n.name << " gives no output for good input";
    rounds = std::max(rounds, n.cases.size());
  }
  std::vector<Outcome> outcomes;
  for (std::size_t r = 0; r < rounds; ++r)
    for (auto& n : nodes)
      if (r < n.cases.size()) outcomes.push_back(runCase(n, n.cases[r], rosout));

  std::printf("\nbad-input campaign: %zu cases\n", outcomes.size());
  for (const auto& o : outcomes)
    std::printf("%s %-22s %-62s %s\n", o.ok ? "  ok  " : "FAILED", o.node.c_str(), o.name.c_str(), o.result.c_str());
}

// ---- start-up files ----------------------------------------------------------------------------

namespace {

/// A folder of broken files, removed at the end.
class Scratch {
 public:
  Scratch() : root_(fs::temp_directory_path() / ("pp_bad_input_" + std::to_string(::getpid()))) {
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  ~Scratch() { fs::remove_all(root_); }
  std::string path(const std::string& name) const { return (root_ / name).string(); }
  /// n pseudo-random bytes.
  std::string garbage(const std::string& name, std::size_t n) const {
    std::mt19937 random(static_cast<unsigned>(n));
    std::string bytes(n, '\0');
    for (char& c : bytes) c = static_cast<char>(random() & 0xff);
    std::ofstream(path(name), std::ios::binary) << bytes;
    return path(name);
  }
  /// The first half of a file.
  std::string truncated(const std::string& name, const std::string& from) const {
    std::ifstream in(from, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(path(name), std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    return path(name);
  }
  std::string copy(const std::string& name, const std::string& from) const {
    fs::copy(from, path(name), fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    return path(name);
  }

 private:
  fs::path root_;
};

using Params = std::vector<std::pair<std::string, XmlRpc::XmlRpcValue>>;

/// Runs the node with these private parameters: it must stop (exit code 1) naming file.
void expectStopsNaming(const std::string& binary, const std::string& what, const Params& params,
                       const std::string& file) {
  static int runs = 0;
  const std::string node = "bic_start_" + std::to_string(++runs);
  for (const auto& [key, value] : params) ros::param::set("/" + node + "/" + key, value);
  const ros::WallTime start = ros::WallTime::now();
  const auto run = pp::testing::runNodeBinary(binary, "__name:=" + node);
  EXPECT_EQ(run.exit_code, 1) << what << ":\n" << run.output;
  EXPECT_NE(run.output.find(file), std::string::npos) << what << ": the output does not name " << file << ":\n"
                                                      << run.output;
  const auto fatal = run.output.find("FATAL");
  std::printf("%s %-62s exit %d in %.1f s: %s\n", run.exit_code == 1 ? "  ok  " : "FAILED", what.c_str(), run.exit_code,
              (ros::WallTime::now() - start).toSec(),
              fatal == std::string::npos ? "(no FATAL line)" : run.output.substr(fatal, 200).c_str());
}

}  // namespace

TEST(BadInputCampaign, CorruptOrMissingFilesStopTheNodeAtStartUpNamingTheFile) {
  const Scratch scratch;
  const std::string data = param("test_data"), model = param("model");
  const std::string model_yaml = model.substr(0, model.size() - 5) + ".yaml";
  std::printf("\nstart-up files:\n");

  // segmentation: the model (ONNX, with its YAML beside).
  expectStopsNaming(SEGMENTATION_BIN, "segmentation: missing model", {{"model", scratch.path("none.onnx")}},
                    scratch.path("none.onnx"));
  scratch.copy("garbage.yaml", model_yaml);
  expectStopsNaming(SEGMENTATION_BIN, "segmentation: model of garbage bytes",
                    {{"model", scratch.garbage("garbage.onnx", 4096)}}, scratch.path("garbage.onnx"));
  scratch.copy("truncated.yaml", model_yaml);
  expectStopsNaming(SEGMENTATION_BIN, "segmentation: truncated model",
                    {{"model", scratch.truncated("truncated.onnx", model)}}, scratch.path("truncated.onnx"));
  scratch.copy("bad_yaml.onnx", model);
  const std::string bad_yaml = scratch.garbage("bad_yaml.yaml", 300);
  expectStopsNaming(SEGMENTATION_BIN, "segmentation: model YAML of garbage bytes",
                    {{"model", scratch.path("bad_yaml.onnx")}}, bad_yaml);

  // tube_localization: the depot map (index, images) and its segmentation model.
  const std::string depot_map = data + "/tube_depot/depot_map";
  const auto tube = [&](const std::string& map) { return Params{{"depot_map", map}, {"mask_source", "topics"}}; };
  expectStopsNaming(TUBE_LOCALIZATION_BIN, "tube_localization: missing depot map", tube(scratch.path("no_map")),
                    scratch.path("no_map"));
  const std::string garbage_index = scratch.copy("garbage_index", depot_map);
  scratch.garbage("garbage_index/depot_map.yaml", 2000);
  expectStopsNaming(TUBE_LOCALIZATION_BIN, "tube_localization: depot_map.yaml of garbage bytes", tube(garbage_index),
                    garbage_index + "/depot_map.yaml");
  const std::string truncated_index = scratch.copy("truncated_index", depot_map);
  scratch.truncated("truncated_index/depot_map.yaml", depot_map + "/depot_map.yaml");
  expectStopsNaming(TUBE_LOCALIZATION_BIN, "tube_localization: truncated depot_map.yaml", tube(truncated_index),
                    truncated_index + "/depot_map.yaml");
  const std::string reference = "references/dense_d100_a070_h160_all_grasshopper_left.png";
  const std::string garbage_image = scratch.copy("garbage_image", depot_map);
  scratch.garbage("garbage_image/" + reference, 5000);
  expectStopsNaming(TUBE_LOCALIZATION_BIN, "tube_localization: reference image of garbage bytes", tube(garbage_image),
                    garbage_image + "/" + reference);
  const std::string truncated_image = scratch.copy("truncated_image", depot_map);
  scratch.truncated("truncated_image/" + reference, depot_map + "/" + reference);
  expectStopsNaming(TUBE_LOCALIZATION_BIN, "tube_localization: truncated reference image", tube(truncated_image),
                    truncated_image + "/" + reference);
  Params segmenting = tube(depot_map);
  segmenting[1].second = "segmentation";
  segmenting.emplace_back("segmentation_model", scratch.path("garbage.onnx"));
  expectStopsNaming(TUBE_LOCALIZATION_BIN, "tube_localization: segmentation model of garbage bytes", segmenting,
                    scratch.path("garbage.onnx"));

  // skyline_localization: the DEM and the skyline database.
  const std::string dem = data + "/skyline/dem.tif", database = data + "/skyline/database.skydb";
  const auto skyline = [](const std::string& d, const std::string& db) {
    return Params{{"dem", d},
                  {"database", db},
                  {"build_database_if_missing", false},
                  {"grid/span_x_m", 1000.0},
                  {"grid/span_y_m", 1000.0}};
  };
  expectStopsNaming(SKYLINE_LOCALIZATION_BIN, "skyline_localization: DEM of garbage bytes",
                    skyline(scratch.garbage("garbage.tif", 100000), database), scratch.path("garbage.tif"));
  expectStopsNaming(SKYLINE_LOCALIZATION_BIN, "skyline_localization: truncated DEM",
                    skyline(scratch.truncated("truncated.tif", dem), database), scratch.path("truncated.tif"));
  expectStopsNaming(SKYLINE_LOCALIZATION_BIN, "skyline_localization: database of garbage bytes",
                    skyline(dem, scratch.garbage("garbage.skydb", 100000)), scratch.path("garbage.skydb"));
  expectStopsNaming(SKYLINE_LOCALIZATION_BIN, "skyline_localization: truncated database",
                    skyline(dem, scratch.truncated("truncated.skydb", database)), scratch.path("truncated.skydb"));

  // stereo_slam: the place-recognition vocabulary.
  const std::string vocabulary = param("vocabulary");
  const auto slam = [](const std::string& v) { return Params{{"slam/loop/vocabulary", v}}; };
  expectStopsNaming(STEREO_SLAM_BIN, "stereo_slam: missing vocabulary", slam(scratch.path("none.yml.gz")),
                    scratch.path("none.yml.gz"));
  expectStopsNaming(STEREO_SLAM_BIN, "stereo_slam: vocabulary of garbage bytes",
                    slam(scratch.garbage("garbage.yml.gz", 100000)), scratch.path("garbage.yml.gz"));
  expectStopsNaming(STEREO_SLAM_BIN, "stereo_slam: truncated vocabulary",
                    slam(scratch.truncated("truncated.yml.gz", vocabulary)), scratch.path("truncated.yml.gz"));
}

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_bad_input_campaign");
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  return result;
}
