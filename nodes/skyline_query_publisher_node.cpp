// skyline_query_publisher: shows a skyline query set (skyline_render_queries, or photographs with
// their true poses) through ROS as a camera for skyline_localization: one query (~index), or each
// in turn (~cycle), at ~rate_hz: <camera>/image (mono8 or bgr8, image_transport),
// <camera>/camera_info and the query's exact sky mask on <camera>/sky_mask, all with one stamp,
// in <camera>_optical_frame; its pitch and roll as tf gravity_frame -> <camera>_optical_frame
// (camera at the origin, no yaw: the heading is what the localization finds); and the true pose
// as tf dem_frame -> <camera>_ground_truth (x east, y north, z = ground + camera height, yaw =
// heading) and on ~ground_truth. One query: static tf; cycling: tf stamped with each image.
#include <cmath>
#include <vector>

#include <geometry_msgs/PoseStamped.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/skyline_query_publisher_config.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/param_loader.h"
#include "planetary_perception/skyline_localization/delineation.h"
#include "planetary_perception/skyline_localization/dem.h"
#include "planetary_perception/skyline_localization/queries.h"

namespace pp = planetary_perception;
namespace sky = planetary_perception::skyline;
namespace glue = planetary_perception::glue;
namespace enc = sensor_msgs::image_encodings;

namespace {

constexpr double kDeg = M_PI / 180.0;

/// One query, ready to publish.
struct Prepared {
  int index = 0;
  sky::Query query;
  sensor_msgs::Image image, mask;
  pp::Pose T_gravity_optical;  ///< pitch and roll only
  pp::Pose T_dem_truth;        ///< position and heading (yaw of the optical axis)
};

Prepared prepare(const sky::QuerySet& set, int index, const sky::Dem& dem, const pp::SkylineQueryPublisherConfig& cfg,
                 const std::string& optical_frame) {
  Prepared p;
  p.index = index;
  p.query = set.queries[index];
  const sky::Query& q = p.query;
  const std::string what = "query " + std::to_string(index) + " of " + set.folder;
  const cv::Mat image = cv::imread(q.image, cv::IMREAD_UNCHANGED);
  if (image.empty() || (image.channels() != 1 && image.channels() != 3) || image.depth() != CV_8U)
    throw std::runtime_error(what + ": " + q.image + " is not a readable 8-bit grey or colour image");
  const cv::Mat mask = cv::imread(q.sky_mask, cv::IMREAD_GRAYSCALE);
  if (mask.empty()) throw std::runtime_error(what + ": cannot read the sky mask " + q.sky_mask);
  const auto size = [](int w, int h) { return std::to_string(w) + "x" + std::to_string(h); };
  if (mask.size() != image.size())
    throw std::runtime_error(what + ": the sky mask " + q.sky_mask + " is " + size(mask.cols, mask.rows) +
                             ", the image " + size(image.cols, image.rows));
  if (image.cols != set.camera_info.width || image.rows != set.camera_info.height)
    throw std::runtime_error(what + ": the image " + q.image + " is " + size(image.cols, image.rows) +
                             ", the set's camera_info " + size(set.camera_info.width, set.camera_info.height));
  std_msgs::Header h;
  h.frame_id = optical_frame;
  p.image = glue::toImageMsg(image, image.channels() == 1 ? enc::MONO8 : enc::BGR8, h);
  p.mask = glue::toImageMsg(mask, enc::MONO8, h);

  const double ground_m = dem.heightAt(q.x_m, q.y_m);
  if (!std::isfinite(ground_m)) {
    char why[200];
    std::snprintf(why, sizeof why, ": its position (%.1f, %.1f) m has no height on the DEM ", q.x_m, q.y_m);
    throw std::runtime_error(what + why + cfg.dem);
  }
  p.T_gravity_optical =
      pp::makePose(sky::levelledFromOptical(q.pitch_deg * kDeg, q.roll_deg * kDeg), Eigen::Vector3d::Zero());
  p.T_dem_truth = pp::makePose(Eigen::AngleAxisd(q.heading_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                               Eigen::Vector3d(q.x_m, q.y_m, ground_m + cfg.camera_height_m));
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "skyline_query_publisher");
  return glue::runNode([] {
    ros::NodeHandle nh, pnh("~");
    const auto cfg = glue::loadConfig<pp::SkylineQueryPublisherConfig>(pnh);
    const auto param = [&pnh](const std::string& key) { return "parameter '" + pnh.resolveName(key) + "': "; };
    const auto set = sky::loadQuerySet(cfg.queries);
    if (!set) throw pp::ConfigError(param("queries") + set.error());
    const int count = static_cast<int>(set->queries.size());
    if (count == 0) throw pp::ConfigError(param("queries") + cfg.queries + " has no queries");
    if (cfg.index >= count)
      throw pp::ConfigError(param("index") + std::to_string(cfg.index) + " is out of range: " + cfg.queries + " has " +
                            std::to_string(count) + " queries (0 to " + std::to_string(count - 1) + ")");
    sky::DemLoadOptions dem_options;
    dem_options.projection = cfg.dem_projection;
    dem_options.source_crs = cfg.dem_source_crs;
    const auto dem = sky::loadDem(cfg.dem, dem_options);
    if (!dem) throw pp::ConfigError(param("dem") + dem.error());
    if (!set->dem_identity.empty() && set->dem_identity != dem->identity)
      ROS_WARN(
          "skyline_query_publisher: the queries of %s were rendered on another DEM than %s (identity %s, this DEM "
          "%s): the ground truth's height is this DEM's",
          cfg.queries.c_str(), cfg.dem.c_str(), set->dem_identity.c_str(), dem->identity.c_str());

    const std::string optical_frame = cfg.camera + "_optical_frame";
    const std::string truth_frame = cfg.camera + "_ground_truth";
    std::vector<Prepared> queries;  // the one published, or all from index on (cycling)
    for (int k = 0; k < (cfg.cycle ? count : 1); ++k)
      queries.push_back(prepare(*set, (cfg.index + k) % count, *dem, cfg, optical_frame));

    image_transport::ImageTransport it(nh);
    image_transport::CameraPublisher camera_pub = it.advertiseCamera(cfg.camera + "/image", 1);
    image_transport::Publisher mask_pub;
    if (cfg.publish_sky_mask) mask_pub = it.advertise(cfg.camera + "/sky_mask", 1);
    ros::Publisher truth_pub = pnh.advertise<geometry_msgs::PoseStamped>("ground_truth", 1, true);
    tf2_ros::StaticTransformBroadcaster static_broadcaster;
    tf2_ros::TransformBroadcaster broadcaster;
    const auto transforms = [&](const Prepared& p, const ros::Time& stamp) {
      return std::vector<geometry_msgs::TransformStamped>{
          glue::toTransformStamped(p.T_gravity_optical, cfg.gravity_frame, optical_frame, stamp),
          glue::toTransformStamped(p.T_dem_truth, cfg.dem_frame, truth_frame, stamp)};
    };
    if (!cfg.cycle) static_broadcaster.sendTransform(transforms(queries[0], ros::Time::now()));
    const auto& q0 = queries[0].query;
    ROS_INFO(
        "skyline_query_publisher: %s of %s (%d queries) at %.2f Hz on %s/{image,camera_info%s}; query %d at (%.1f, "
        "%.1f) m, heading %.2f deg, pitch %.2f deg, roll %.2f deg",
        cfg.cycle ? "cycling through the queries" : "one query", cfg.queries.c_str(), count, cfg.rate_hz,
        nh.resolveName(cfg.camera).c_str(), cfg.publish_sky_mask ? ",sky_mask" : "", queries[0].index, q0.x_m, q0.y_m,
        q0.heading_deg, q0.pitch_deg, q0.roll_deg);

    sensor_msgs::CameraInfo info = glue::toCameraInfoMsg(set->camera_info, queries[0].image.header);
    std::size_t next = 0;
    std::uint32_t seq = 0;
    ros::Timer timer = nh.createTimer(ros::Duration(1.0 / cfg.rate_hz), [&](const ros::TimerEvent&) {
      Prepared& p = queries[next];
      next = (next + 1) % queries.size();
      const ros::Time stamp = ros::Time::now();
      // tf first, so that the localization finds the orientation at the image's stamp.
      if (cfg.cycle) broadcaster.sendTransform(transforms(p, stamp));
      for (auto* h : {&p.image.header, &p.mask.header, &info.header}) h->stamp = stamp, h->seq = seq;
      ++seq;
      geometry_msgs::PoseStamped truth;
      truth.header.stamp = stamp;
      truth.header.frame_id = cfg.dem_frame;
      truth.pose = glue::toPoseMsg(p.T_dem_truth);
      truth_pub.publish(truth);
      if (cfg.publish_sky_mask) mask_pub.publish(p.mask);
      camera_pub.publish(p.image, info);
    });
    ros::spin();
  });
}
