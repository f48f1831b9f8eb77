// tube_localization: the Fetch camera and every sample tube located against the depot map from
// rock features (the tube-localization paper's Eq. 5). Subscribes the rectified Fetch pair with
// its camera_info (and rock masks, unless it segments itself) in sync; publishes ~tube_pose, the
// full ~result and a ~matches image; tf: the depot map's frames, and the estimate as map -> odom
// (or map -> base_link); service ~localize.
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <image_transport/image_transport.h>
#include <image_transport/subscriber_filter.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/LocalizeTube.h"
#include "planetary_perception/TubeLocalization.h"
#include "planetary_perception/common/frames.h"
#include "planetary_perception/common/memory.h"
#include "planetary_perception/ros/activity.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/param_loader.h"
#include "planetary_perception/ros/tf_lookup.h"
#include "planetary_perception/segmentation/segmenter.h"
#include "planetary_perception/tube_localization/tube_localization_config.h"

namespace pp = planetary_perception;
namespace tl = planetary_perception::tube_localization;
namespace glue = planetary_perception::glue;
namespace enc = sensor_msgs::image_encodings;
using sensor_msgs::CameraInfo;
using sensor_msgs::CameraInfoConstPtr;
using sensor_msgs::Image;
using sensor_msgs::ImageConstPtr;

namespace {

/// (rotation, translation) order of the core library to ROS's (x, y, z, rot_x, rot_y, rot_z).
pp::Matrix6d rosOrder(const pp::Matrix6d& c) {
  pp::Matrix6d p = pp::Matrix6d::Zero();
  p.topRightCorner<3, 3>().setIdentity();
  p.bottomLeftCorner<3, 3>().setIdentity();
  return p * c * p.transpose();
}

geometry_msgs::PoseWithCovariance poseMsg(const pp::Pose& T, const pp::Matrix6d& covariance) {
  return glue::toPoseWithCovarianceMsg({T, rosOrder(covariance)});
}

/// The latest synchronised Fetch pair.
struct Pair {
  ImageConstPtr left, right, mask_left, mask_right;
  CameraInfoConstPtr info_left, info_right;
};

class TubeLocalizationNode {
 public:
  TubeLocalizationNode(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), pnh_(pnh), it_(nh), listener_(tf_) {
    cfg_ = glue::loadConfig<tl::TubeLocalizationConfig>(pnh);
    auto map = tl::loadDepotMap(cfg_.depot_map);
    if (!map) throw pp::ConfigError("parameter '" + pnh.resolveName("depot_map") + "': " + map.error());
    std::vector<std::string> notes;
    auto localizer = tl::Localizer::create(*map, cfg_.localizer, &notes);
    if (!localizer) throw pp::ConfigError("tube_localization: " + localizer.error());
    for (const auto& n : notes) ROS_INFO("tube_localization: %s", n.c_str());
    localizer_ = std::make_unique<tl::Localizer>(std::move(localizer.value()));
    const auto& tubes = localizer_->map().tubes;
    if (cfg_.target_tube.empty() && !tubes.empty()) cfg_.target_tube = tubes.front().id;
    if (!cfg_.target_tube.empty() &&
        std::none_of(tubes.begin(), tubes.end(), [&](const tl::DepotTube& t) { return t.id == cfg_.target_tube; }))
      throw pp::ConfigError("parameter '" + pnh.resolveName("target_tube") + "': '" + cfg_.target_tube +
                            "' is not a tube of " + cfg_.depot_map);
    if (cfg_.mask_source == "segmentation") {
      auto seg = pp::segmentation::Segmenter::load(cfg_.segmentation_model);
      if (!seg) throw pp::ConfigError("parameter '" + pnh.resolveName("segmentation_model") + "': " + seg.error());
      segmenter_ = std::make_unique<pp::segmentation::Segmenter>(std::move(seg.value()));
      rock_index_ = segmenter_->classIndex(cfg_.rock_class);
      if (rock_index_ < 0)
        throw pp::ConfigError("parameter '" + pnh.resolveName("rock_class") + "': '" + cfg_.rock_class +
                              "' is not a class of " + cfg_.segmentation_model);
    }

    if (cfg_.publish_map_frames) publishMapFrames();
    tube_pub_ = pnh.advertise<geometry_msgs::PoseWithCovarianceStamped>("tube_pose", 1);
    result_pub_ = pnh.advertise<planetary_perception::TubeLocalization>("result", 1);
    image_transport::ImageTransport pit(pnh);
    matches_pub_ = pit.advertise("matches", 1);
    service_ = pnh.advertiseService("localize", &TubeLocalizationNode::onService, this);
    subscribe();
    diagnostics_.setHardwareID("fetch_camera");
    diagnostics_.add("tube localization", this, &TubeLocalizationNode::diagnose);
    diagnostics_timer_ = nh.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) {
      diagnostics_.update();
      std::lock_guard<std::mutex> lock(mutex_);
      if (unpaired_left_ > cfg_.queue_size) ROS_WARN_THROTTLE(10.0, "tube_localization: %s", unpairedMessage().c_str());
    });
    ROS_INFO("tube_localization: depot map %s (%zu reference pairs, %zu tubes), masks from %s, %s sync",
             cfg_.depot_map.c_str(), localizer_->map().references.size(), tubes.size(), cfg_.mask_source.c_str(),
             cfg_.sync.c_str());
  }

 private:
  using Exact4 = message_filters::sync_policies::ExactTime<Image, Image, CameraInfo, CameraInfo>;
  using Approx4 = message_filters::sync_policies::ApproximateTime<Image, Image, CameraInfo, CameraInfo>;
  using Exact6 = message_filters::sync_policies::ExactTime<Image, Image, CameraInfo, CameraInfo, Image, Image>;
  using Approx6 = message_filters::sync_policies::ApproximateTime<Image, Image, CameraInfo, CameraInfo, Image, Image>;

  void subscribe() {
    const int q = cfg_.queue_size;
    left_.subscribe(it_, "left/image_rect", q);
    right_.subscribe(it_, "right/image_rect", q);
    left_info_.subscribe(nh_, "left/camera_info", q);
    right_info_.subscribe(nh_, "right/camera_info", q);
    const bool exact = cfg_.sync == "exact";
    // Left images that never make a pair mean stamps that do not match: counted for the warning.
    left_.registerCallback(boost::function<void(const ImageConstPtr&)>([this](const ImageConstPtr&) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++unpaired_left_;
    }));
    if (cfg_.mask_source == "topics") {
      mask_left_.subscribe(it_, "left/mask_rock", q);
      mask_right_.subscribe(it_, "right/mask_rock", q);
      if (exact) {
        exact6_ = std::make_unique<message_filters::Synchronizer<Exact6>>(Exact6(q), left_, right_, left_info_,
                                                                          right_info_, mask_left_, mask_right_);
        exact6_->registerCallback(&TubeLocalizationNode::onPairWithMasks, this);
      } else {
        approx6_ = std::make_unique<message_filters::Synchronizer<Approx6>>(Approx6(q), left_, right_, left_info_,
                                                                            right_info_, mask_left_, mask_right_);
        approx6_->setMaxIntervalDuration(ros::Duration(cfg_.max_interval_s));
        approx6_->registerCallback(&TubeLocalizationNode::onPairWithMasks, this);
      }
    } else if (exact) {
      exact4_ =
          std::make_unique<message_filters::Synchronizer<Exact4>>(Exact4(q), left_, right_, left_info_, right_info_);
      exact4_->registerCallback(&TubeLocalizationNode::onPairAlone, this);
    } else {
      approx4_ =
          std::make_unique<message_filters::Synchronizer<Approx4>>(Approx4(q), left_, right_, left_info_, right_info_);
      approx4_->setMaxIntervalDuration(ros::Duration(cfg_.max_interval_s));
      approx4_->registerCallback(&TubeLocalizationNode::onPairAlone, this);
    }
  }

  void onPairWithMasks(const ImageConstPtr& l, const ImageConstPtr& r, const CameraInfoConstPtr& li,
                       const CameraInfoConstPtr& ri, const ImageConstPtr& ml, const ImageConstPtr& mr) {
    onPair({l, r, ml, mr, li, ri});
  }
  void onPairAlone(const ImageConstPtr& l, const ImageConstPtr& r, const CameraInfoConstPtr& li,
                   const CameraInfoConstPtr& ri) {
    onPair({l, r, nullptr, nullptr, li, ri});
  }

  void publishMapFrames() {
    const ros::Time now = ros::Time::now();
    std::vector<geometry_msgs::TransformStamped> statics;
    const auto& map = localizer_->map();
    for (std::size_t k = 0; k < map.references.size(); ++k)
      statics.push_back(
          glue::toTransformStamped(map.references[k].T_map_cam, cfg_.map_frame, pp::frames::m2020Camera(k), now));
    for (const auto& t : map.tubes)
      statics.push_back(glue::toTransformStamped(t.T_map_tube, cfg_.map_frame, pp::frames::tube(t.id), now));
    static_broadcaster_.sendTransform(statics);
  }

  void onPair(const Pair& pair) {
    activity_.input();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      latest_ = pair;
      unpaired_left_ = 0;
    }
    if (!cfg_.localize_every_pair) return;
    const ros::Time stamp = pair.left->header.stamp;
    if (!last_localized_.isZero() && (stamp - last_localized_).toSec() < cfg_.min_period_s) return;
    auto msg = localize(pair, std::nullopt);
    last_localized_ = stamp;
    if (msg.status != msg.SUCCESS)
      ROS_WARN_THROTTLE(5.0, "tube_localization: pair at %.3f: %s", stamp.toSec(), msg.message.c_str());
  }

  bool onService(planetary_perception::LocalizeTube::Request& req, planetary_perception::LocalizeTube::Response& res) {
    Pair pair;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      pair = latest_;
    }
    if (!pair.left) {
      res.success = false;
      res.message = "no synchronised Fetch pair received yet on " + left_.getTopic() + " and " + right_.getTopic();
      res.result.status = res.result.BAD_INPUT;
      res.result.message = res.message;
      return true;
    }
    if (req.reference_index < -1 || req.reference_index >= static_cast<int>(localizer_->map().references.size())) {
      res.success = false;
      res.message = "reference_index " + std::to_string(req.reference_index) + " is not -1 or an index below " +
                    std::to_string(localizer_->map().references.size());
      res.result.status = res.result.NO_REFERENCE;
      res.result.message = res.message;
      return true;
    }
    std::optional<std::size_t> reference;
    if (req.reference_index >= 0) reference = static_cast<std::size_t>(req.reference_index);
    res.result = localize(pair, reference);
    res.success = res.result.status == res.result.SUCCESS;
    res.message = res.result.message;
    return true;
  }

  /// Converts, localizes, publishes; the result message says what happened in every case.
  planetary_perception::TubeLocalization localize(const Pair& pair, const std::optional<std::size_t>& reference) {
    const ros::WallTime start = ros::WallTime::now();
    planetary_perception::TubeLocalization msg;
    msg.header = pair.left->header;
    const auto fail = [&](std::uint8_t status, const std::string& why) {
      msg.status = status;
      msg.message = why;
      msg.processing_time_s = (ros::WallTime::now() - start).toSec();
      result_pub_.publish(msg);
      std::lock_guard<std::mutex> lock(mutex_);
      last_status_ = status, last_message_ = why;
      ++failures_;
      activity_.processed(msg.processing_time_s, false);
      return msg;
    };
    if (pair.left->header.frame_id.empty()) return fail(msg.BAD_INPUT, "the left image has no frame_id");
    auto camera =
        pp::StereoCamera::fromCameraInfo(glue::toCameraInfo(*pair.info_left), glue::toCameraInfo(*pair.info_right));
    if (!camera) return fail(msg.BAD_INPUT, "camera_info on " + left_info_.getTopic() + ": " + camera.error());
    tl::StereoObservation obs;
    for (auto [in, out] : {std::pair{&pair.left, &obs.left}, std::pair{&pair.right, &obs.right}}) {
      const std::string topic = (in == &pair.left ? left_ : right_).getTopic();
      if (const auto size = glue::checkImageSize(**in, cfg_.max_image_px); !size)
        return fail(msg.BAD_INPUT, "image on " + topic + ": " + size.error());
      auto image = glue::toMono8OrBgr8(**in);
      if (!image) return fail(msg.BAD_INPUT, "image on " + topic + ": " + image.error());
      *out = *image;
    }
    if (segmenter_) {
      for (auto [image, mask] : {std::pair{&obs.left, &obs.mask_left}, std::pair{&obs.right, &obs.mask_right}}) {
        auto out = segmenter_->run(*image);
        if (!out) return fail(msg.BAD_INPUT, "segmentation: " + out.error());
        *mask = pp::segmentation::Segmenter::mask(*out, rock_index_, cfg_.rock_threshold);
      }
    } else if (pair.mask_left) {
      for (auto [in, out] :
           {std::pair{&pair.mask_left, &obs.mask_left}, std::pair{&pair.mask_right, &obs.mask_right}}) {
        auto mask = glue::toCvImage(**in, enc::MONO8);
        if (!mask)
          return fail(msg.BAD_INPUT, "rock mask on " + (in == &pair.mask_left ? mask_left_ : mask_right_).getTopic() +
                                         ": " + mask.error());
        *out = *mask;
      }
    }

    if (const std::string p = localizer_->problemWith(*camera, obs); !p.empty()) return fail(msg.BAD_INPUT, p);
    // Without a rock pixel there is nothing to detect features on: say so, not "0 circular matches".
    for (const bool left : {true, false}) {
      const cv::Mat& mask = left ? obs.mask_left : obs.mask_right;
      if (mask.empty() || cv::countNonZero(mask) > 0) continue;
      const std::string source = segmenter_ ? "the segmentation of " + (left ? left_ : right_).getTopic()
                                            : (left ? mask_left_ : mask_right_).getTopic();
      return fail(msg.TOO_FEW_MATCHES,
                  "the rock mask from " + source + " has no rock pixel: no features to localize from");
    }

    // The prior: where tf says the Fetch camera is (our own last estimate, odometry or a guess).
    std::optional<pp::Pose> prior;
    if (!reference) {
      auto T = glue::lookupTransform(tf_, cfg_.map_frame, msg.header.frame_id, msg.header.stamp, ros::Duration(0));
      if (!T) T = glue::lookupTransform(tf_, cfg_.map_frame, msg.header.frame_id, ros::Time(0), ros::Duration(0));
      if (T) prior = *T;
    }
    const auto loc = localizer_->localize(*camera, obs, prior, reference);
    if (!loc) {
      const auto kind = tl::motionFailureOf(loc.error());
      return fail(kind == tl::MotionFailure::kNoConsensus    ? msg.RANSAC_FAILED
                  : kind == tl::MotionFailure::kNotConverged ? msg.NOT_CONVERGED
                                                             : msg.TOO_FEW_MATCHES,
                  loc.error());
    }

    const auto& map = localizer_->map();
    const auto& ref = map.references[loc->reference];
    msg.status = msg.SUCCESS;
    msg.reference_frame = pp::frames::m2020Camera(loc->reference);
    msg.reference_index = static_cast<std::uint32_t>(loc->reference);
    const tl::TubePose reference_pose = tl::tubeInCamera(loc->motion, ref.T_map_cam, {"", ref.T_map_cam});
    msg.T_fetchcam_m2020cam = poseMsg(reference_pose.T_cam_tube, reference_pose.covariance);
    for (const auto& t : loc->tubes) {
      planetary_perception::TubePose tp;
      tp.id = t.id;
      tp.pose = poseMsg(t.T_cam_tube, t.covariance);
      msg.tubes.push_back(tp);
    }
    msg.fetch_features = static_cast<std::uint32_t>(loc->fetch_features.left.keypoints.size());
    msg.reference_features = static_cast<std::uint32_t>(
        localizer_->referenceFeatures(loc->reference, loc->motion.light_channel).left.keypoints.size());
    msg.light_channel = loc->motion.light_channel;
    msg.circular_matches = static_cast<std::uint32_t>(loc->motion.circular_matches);
    msg.guided_matches = loc->motion.guided ? static_cast<std::uint32_t>(loc->motion.matches) : 0;
    msg.inliers = static_cast<std::uint32_t>(loc->motion.inliers);
    msg.reprojection_rms_px = loc->motion.rms_px;
    char summary[160];
    if (loc->motion.guided)
      std::snprintf(summary, sizeof summary,
                    ": %d inliers of %d guided matches (%d circular), rms %.2f px, %zu references tried",
                    loc->motion.inliers, loc->motion.matches, loc->motion.circular_matches, loc->motion.rms_px,
                    loc->attempts.size());
    else
      std::snprintf(summary, sizeof summary, ": %d inliers of %d circular matches, rms %.2f px, %zu references tried",
                    loc->motion.inliers, loc->motion.matches, loc->motion.rms_px, loc->attempts.size());
    msg.message = "localized against " + ref.id + summary + (loc->motion.light_channel ? ", light channel" : "");
    msg.processing_time_s = (ros::WallTime::now() - start).toSec();
    result_pub_.publish(msg);
    for (const auto& t : msg.tubes)
      if (t.id == cfg_.target_tube) {
        geometry_msgs::PoseWithCovarianceStamped p;
        p.header = msg.header;
        p.pose = t.pose;
        tube_pub_.publish(p);
      }
    if (cfg_.publish_tf) publishEstimate(loc->T_map_cam, msg.header);
    if (matches_pub_.getNumSubscribers() > 0) publishMatches(*loc, obs.left, msg.header);
    std::lock_guard<std::mutex> lock(mutex_);
    last_status_ = msg.status, last_message_ = msg.message;
    ++successes_;
    light_channel_successes_ += loc->motion.light_channel;
    activity_.processed(msg.processing_time_s, true);
    return msg;
  }

  /// map -> odom when odometry publishes odom -> base, else map -> base (or map -> camera frame when
  /// the camera is not on the rover's tf tree), so that tf gives camera -> tube_<id>.
  void publishEstimate(const pp::Pose& T_map_cam, const std_msgs::Header& header) {
    if (header.stamp == last_tf_stamp_) return;  // tf2 drops (and warns about) a repeated stamp
    last_tf_stamp_ = header.stamp;
    const ros::Duration wait(0.05);
    const auto T_cam_base = glue::lookupTransform(tf_, header.frame_id, cfg_.base_frame, header.stamp, wait);
    if (!T_cam_base) {
      broadcaster_.sendTransform(glue::toTransformStamped(T_map_cam, cfg_.map_frame, header.frame_id, header.stamp));
      return;
    }
    const pp::Pose T_map_base = T_map_cam * *T_cam_base;
    const auto T_odom_base = glue::lookupTransform(tf_, cfg_.odom_frame, cfg_.base_frame, header.stamp, wait);
    if (T_odom_base)
      broadcaster_.sendTransform(
          glue::toTransformStamped(T_map_base * T_odom_base->inverse(), cfg_.map_frame, cfg_.odom_frame, header.stamp));
    else
      broadcaster_.sendTransform(glue::toTransformStamped(T_map_base, cfg_.map_frame, cfg_.base_frame, header.stamp));
  }

  /// The reference's left image beside the Fetch left image, inliers joined by lines.
  void publishMatches(const tl::Localization& loc, const cv::Mat& fetch_left, const std_msgs::Header& header) {
    cv::Mat& reference_left = reference_left_[loc.reference];  // read once per reference
    if (reference_left.empty()) {
      auto ref = tl::loadReferenceImages(localizer_->map(), localizer_->map().references[loc.reference]);
      if (!ref) {
        ROS_ERROR_THROTTLE(10.0, "tube_localization: no ~matches image: %s", ref.error().c_str());
        return;
      }
      reference_left = ref->left;
    }
    const auto bgr = [](const cv::Mat& m) {
      cv::Mat out;
      if (m.channels() == 1)
        cv::cvtColor(m, out, cv::COLOR_GRAY2BGR);
      else
        out = m.clone();
      return out;
    };
    const cv::Mat a = bgr(reference_left), b = bgr(fetch_left);
    const int h = std::max(a.rows, b.rows);
    cv::Mat canvas(h, a.cols + b.cols, CV_8UC3, cv::Scalar::all(0));
    a.copyTo(canvas(cv::Rect(0, 0, a.cols, a.rows)));
    b.copyTo(canvas(cv::Rect(a.cols, 0, b.cols, b.rows)));
    const auto& fr = localizer_->referenceFeatures(loc.reference, loc.motion.light_channel);
    for (const int k : loc.motion.inlier_matches) {
      const auto& m = loc.matches[k];
      const cv::Point2f p = fr.left.keypoints[m.left_i].pt;
      const cv::Point2f q = loc.fetch_features.left.keypoints[m.left_j].pt + cv::Point2f(a.cols, 0);
      cv::line(canvas, p, q, cv::Scalar(0, 255, 0), 1, cv::LINE_AA);
      cv::circle(canvas, p, 3, cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
      cv::circle(canvas, q, 3, cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
    }
    matches_pub_.publish(glue::toImageMsg(canvas, enc::BGR8, header));
  }

  std::string unpairedMessage() const {
    return std::to_string(unpaired_left_) + " images on " + left_.getTopic() +
           " since the last synchronised pair: the stamps of the left and right images, their camera_info" +
           (cfg_.mask_source == "topics" ? " and the rock masks" : "") + " must " +
           (cfg_.sync == "exact" ? "be equal" : "lie within max_interval_s");
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (unpaired_left_ > cfg_.queue_size)
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, unpairedMessage());
    else if (activity_.inputs() == 0)
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no synchronised Fetch pair received yet");
    else if (last_status_ == planetary_perception::TubeLocalization::SUCCESS)
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, last_message_);
    else
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, last_message_);
    stat.add("state", activity_.inputs() == 0                                           ? "waiting for a pair"
                      : last_status_ == planetary_perception::TubeLocalization::SUCCESS ? "localized"
                                                                                        : "last localization failed");
    activity_.addTo(stat);
    stat.add("pairs received", activity_.inputs());
    stat.add("localizations", successes_);
    stat.add("of them from the light channel", light_channel_successes_);
    stat.add("failures", failures_);
    stat.add("reference pairs", localizer_->map().references.size());
  }

  ros::NodeHandle nh_, pnh_;
  tl::TubeLocalizationConfig cfg_;
  std::unique_ptr<tl::Localizer> localizer_;
  std::unique_ptr<pp::segmentation::Segmenter> segmenter_;
  std::map<std::size_t, cv::Mat> reference_left_;  ///< for ~matches
  int rock_index_ = -1;
  image_transport::ImageTransport it_;
  image_transport::SubscriberFilter left_, right_, mask_left_, mask_right_;
  message_filters::Subscriber<CameraInfo> left_info_, right_info_;
  std::unique_ptr<message_filters::Synchronizer<Exact4>> exact4_;
  std::unique_ptr<message_filters::Synchronizer<Approx4>> approx4_;
  std::unique_ptr<message_filters::Synchronizer<Exact6>> exact6_;
  std::unique_ptr<message_filters::Synchronizer<Approx6>> approx6_;
  ros::Publisher tube_pub_, result_pub_;
  image_transport::Publisher matches_pub_;
  ros::ServiceServer service_;
  tf2_ros::Buffer tf_;
  tf2_ros::TransformListener listener_;
  tf2_ros::TransformBroadcaster broadcaster_;
  tf2_ros::StaticTransformBroadcaster static_broadcaster_;
  diagnostic_updater::Updater diagnostics_;
  ros::Timer diagnostics_timer_;

  std::mutex mutex_;
  Pair latest_;
  ros::Time last_localized_, last_tf_stamp_;
  std::uint8_t last_status_ = planetary_perception::TubeLocalization::SUCCESS;
  std::string last_message_;
  long successes_ = 0, light_channel_successes_ = 0, failures_ = 0, unpaired_left_ = 0;
  glue::Activity activity_;  ///< its own lock: also counted by the service
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "tube_localization");
  pp::keepFreedMemory();  // SIFT's scale space, reused from pair to pair
  return pp::glue::runNode([] {
    TubeLocalizationNode node(ros::NodeHandle(), ros::NodeHandle("~"));
    ros::spin();
  });
}
