// depot_publisher: shows a synthetic depot through ROS before the localization nodes exist, and
// feeds them: the Mars 2020 reference cameras and the tube as static tf (map -> m2020_camera_<k>,
// map -> tube_<id>), one capture as the Fetch stereo pair (image_rect + camera_info, left and
// right, one stamp), and its ground truth (~ground_truth/fetch_camera_pose, and the static frame
// fetch_camera_ground_truth for rviz).
#include <geometry_msgs/PoseStamped.h>
#include <image_transport/image_transport.h>
#include <ros/ros.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/frames.h"
#include "planetary_perception/ros/conversions.h"
#include "planetary_perception/ros/param_loader.h"
#include "planetary_perception/world/depot_publisher_config.h"

namespace pp = planetary_perception;
namespace glue = planetary_perception::glue;

namespace {

sensor_msgs::Image loadImage(const std::string& path, const std::string& frame) {
  const cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (image.empty()) throw std::runtime_error(path + ": cannot read image");
  std_msgs::Header h;
  h.frame_id = frame;
  return glue::toImageMsg(
      image, image.channels() == 3 ? sensor_msgs::image_encodings::BGR8 : sensor_msgs::image_encodings::MONO8, h);
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "depot_publisher");
  return glue::runNode([] {
    ros::NodeHandle nh, pnh("~");
    const auto cfg = glue::loadConfig<pp::world::DepotPublisherConfig>(pnh);
    const auto ds = pp::world::loadCaptureDataset(cfg.dataset);
    if (!ds) throw std::runtime_error(ds.error());
    if (!ds->scenes.count(cfg.density))
      throw pp::ConfigError("parameter '" + pnh.resolveName("density") + "': the dataset has no " + cfg.density +
                            " depot");
    const auto refs = pp::world::referenceCaptures(*ds, cfg);
    if (!refs) throw std::runtime_error(refs.error());
    const auto fetch = pp::world::fetchCapture(*ds, cfg);
    if (!fetch) throw pp::ConfigError("parameter '" + pnh.resolveName("fetch_capture") + "': " + fetch.error());

    namespace fr = pp::frames;
    const ros::Time now = ros::Time::now();
    std::vector<geometry_msgs::TransformStamped> statics;
    for (std::size_t k = 0; k < refs->size(); ++k)
      statics.push_back(glue::toTransformStamped((*refs)[k].T_map_cam, fr::kMap, fr::m2020Camera(k), now));
    const auto& depot = ds->scenes.at(cfg.density);
    statics.push_back(glue::toTransformStamped(depot.T_map_tube, fr::kMap, fr::tube(depot.tube_id), now));
    statics.push_back(glue::toTransformStamped(fetch->T_map_cam, fr::kMap, "fetch_camera_ground_truth", now));
    tf2_ros::StaticTransformBroadcaster broadcaster;
    broadcaster.sendTransform(statics);

    sensor_msgs::Image left = loadImage(ds->path(fetch->left), fr::kFetchCameraLeftOptical);
    sensor_msgs::Image right = loadImage(ds->path(fetch->right), fr::kFetchCameraRightOptical);
    const auto& rig = ds->rigs.at(fetch->rig);
    sensor_msgs::CameraInfo left_info = glue::toCameraInfoMsg(rig.left, left.header);
    sensor_msgs::CameraInfo right_info = glue::toCameraInfoMsg(rig.right, right.header);

    image_transport::ImageTransport it(nh);
    image_transport::CameraPublisher pub_left = it.advertiseCamera(cfg.camera_namespace + "/left/image_rect", 1);
    image_transport::CameraPublisher pub_right = it.advertiseCamera(cfg.camera_namespace + "/right/image_rect", 1);
    ros::Publisher pub_truth = pnh.advertise<geometry_msgs::PoseStamped>("ground_truth/fetch_camera_pose", 1, true);
    ROS_INFO("depot %s of %s: %zu reference cameras, tube_%s, Fetch pair '%s' at %.2f Hz on %s/{left,right}/image_rect",
             cfg.density.c_str(), cfg.dataset.c_str(), refs->size(), depot.tube_id.c_str(), fetch->id.c_str(),
             cfg.rate_hz, cfg.camera_namespace.c_str());

    std::uint32_t seq = 0;
    ros::Timer timer = nh.createTimer(ros::Duration(1.0 / cfg.rate_hz), [&](const ros::TimerEvent&) {
      // One stamp for both cameras and the ground truth, as a synchronised stereo pair has.
      const ros::Time stamp = ros::Time::now();
      for (auto* h : {&left.header, &right.header, &left_info.header, &right_info.header}) {
        h->stamp = stamp;
        h->seq = seq;
      }
      pub_left.publish(left, left_info);
      pub_right.publish(right, right_info);
      geometry_msgs::PoseStamped truth;
      truth.header.stamp = stamp;
      truth.header.frame_id = fr::kMap;
      truth.pose = glue::toPoseMsg(fetch->T_map_cam);
      pub_truth.publish(truth);
      ++seq;
    });
    ros::spin();
  });
}
