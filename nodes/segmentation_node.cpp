// segmentation: per-pixel classes of a camera image from a trained network. Subscribes `image`
// (image_transport) only while someone listens to an output; publishes `labels` (mono8 class
// indices of the model's classes), one `mask_<class>` (mono8 0/255) per configured mask, and
// `overlay` (bgr8) for rviz, all with the input's header; diagnostics on /diagnostics.
#include <chrono>
#include <memory>

#include <diagnostic_updater/diagnostic_updater.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/image_encodings.h>

#include "planetary_perception/ros/activity.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/param_loader.h"
#include "planetary_perception/segmentation/segmentation_config.h"
#include "planetary_perception/segmentation/segmenter.h"

namespace pp = planetary_perception;
namespace seg = planetary_perception::segmentation;
namespace enc = sensor_msgs::image_encodings;

namespace {

class SegmentationNode {
 public:
  SegmentationNode(ros::NodeHandle nh, ros::NodeHandle pnh) : it_(nh) {
    cfg_ = pp::glue::loadConfig<seg::SegmentationConfig>(pnh);
    auto loaded = seg::Segmenter::load(cfg_.model);
    if (!loaded) throw pp::ConfigError("parameter '" + pnh.resolveName("model") + "': " + loaded.error());
    segmenter_ = std::make_unique<seg::Segmenter>(std::move(loaded.value()));
    segmenter_->setTopConnected(cfg_.top_connected);
    if (!cfg_.edge_refinement) segmenter_->setEdgeRefinement({});
    for (std::size_t i = 0; i < cfg_.masks.size(); ++i)
      if (segmenter_->classIndex(cfg_.masks[i].class_name) < 0)
        throw pp::ConfigError("parameter '" + pnh.resolveName("masks") + "[" + std::to_string(i) + "]/class': '" +
                              cfg_.masks[i].class_name + "' is not a class of " + cfg_.model);
    auto connect = [this](const image_transport::SingleSubscriberPublisher&) { updateSubscription(); };
    labels_pub_ = it_.advertise("labels", 1, connect, connect);
    for (const auto& m : cfg_.masks) mask_pubs_.push_back(it_.advertise("mask_" + m.class_name, 1, connect, connect));
    if (cfg_.publish_overlay) overlay_pub_ = it_.advertise("overlay", 1, connect, connect);
    diagnostics_.setHardwareID(cfg_.model);
    diagnostics_.add("segmentation", this, &SegmentationNode::diagnose);
    diagnostics_timer_ = nh.createTimer(ros::Duration(1.0), [this](const ros::TimerEvent&) { diagnostics_.update(); });
    ROS_INFO("segmentation: model %s (%zu classes), %zu masks; waiting for subscribers", cfg_.model.c_str(),
             segmenter_->classes().size(), cfg_.masks.size());
  }

 private:
  // Subscribe only while someone listens: a network on every frame is the expensive part.
  void updateSubscription() {
    std::size_t listeners = labels_pub_.getNumSubscribers() + overlay_pub_.getNumSubscribers();
    for (const auto& p : mask_pubs_) listeners += p.getNumSubscribers();
    if (listeners > 0 && !sub_)
      sub_ = it_.subscribe("image", 1, &SegmentationNode::onImage, this);
    else if (listeners == 0 && sub_)
      sub_.shutdown();
  }

  void onImage(const sensor_msgs::ImageConstPtr& msg) {
    activity_.input();
    const auto start = std::chrono::steady_clock::now();
    auto image = pp::glue::toMono8OrBgr8(*msg);
    if (!image) {
      ROS_ERROR_THROTTLE(5.0, "segmentation: dropping image on %s (stamp %.3f): %s", sub_.getTopic().c_str(),
                         msg->header.stamp.toSec(), image.error().c_str());
      fail(start, image.error());
      return;
    }
    auto out = segmenter_->run(*image);
    if (!out) {
      ROS_ERROR_THROTTLE(5.0, "segmentation: %s", out.error().c_str());
      fail(start, out.error());
      return;
    }
    labels_pub_.publish(pp::glue::toImageMsg(out->labels, enc::MONO8, msg->header));
    for (std::size_t i = 0; i < cfg_.masks.size(); ++i) {
      const auto& m = cfg_.masks[i];
      const cv::Mat mask = seg::Segmenter::mask(*out, segmenter_->classIndex(m.class_name), m.threshold, m.min_blob_px);
      mask_pubs_[i].publish(pp::glue::toImageMsg(mask, enc::MONO8, msg->header));
    }
    if (overlay_pub_.getNumSubscribers() > 0)
      overlay_pub_.publish(pp::glue::toImageMsg(seg::Segmenter::overlay(*image, out->labels, cfg_.overlay_alpha),
                                                enc::BGR8, msg->header));
    activity_.processed(secondsSince(start), true);
    last_problem_.clear();
  }

  static double secondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  void fail(std::chrono::steady_clock::time_point start, const std::string& why) {
    activity_.processed(secondsSince(start), false);
    last_problem_ = why;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    using diagnostic_msgs::DiagnosticStatus;
    if (!sub_)
      stat.summary(DiagnosticStatus::OK, "idle: nobody subscribes to an output");
    else if (activity_.inputs() == 0)
      stat.summary(DiagnosticStatus::WARN, "no image received yet on " + sub_.getTopic());
    else if (!last_problem_.empty())
      stat.summary(DiagnosticStatus::WARN, "last image dropped: " + last_problem_);
    else
      stat.summary(DiagnosticStatus::OK, "segmenting " + sub_.getTopic());
    stat.add("state", sub_ ? "subscribed" : "idle");
    activity_.addTo(stat);
    stat.add("model", cfg_.model);
  }

  seg::SegmentationConfig cfg_;
  std::unique_ptr<seg::Segmenter> segmenter_;
  image_transport::ImageTransport it_;
  image_transport::Subscriber sub_;
  image_transport::Publisher labels_pub_, overlay_pub_;
  std::vector<image_transport::Publisher> mask_pubs_;
  pp::glue::Activity activity_;
  std::string last_problem_;  ///< why the last image gave no output (empty after a success)
  diagnostic_updater::Updater diagnostics_;
  ros::Timer diagnostics_timer_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "segmentation");
  return pp::glue::runNode([] {
    SegmentationNode node(ros::NodeHandle(), ros::NodeHandle("~"));
    ros::spin();
  });
}
