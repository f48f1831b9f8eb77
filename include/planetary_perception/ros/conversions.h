// Conversions between ROS messages and the ROS-free types of the core libraries. Every conversion
// has its inverse and a round-trip test. Conversions of user data that can fail return a Result
// naming what is wrong; the caller logs it with the topic and drops the message.
#pragma once

#include <cstdint>
#include <string>

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/PoseWithCovariance.h>
#include <geometry_msgs/Transform.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Twist.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <opencv2/core.hpp>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"

namespace planetary_perception::glue {

// ---- geometry ----------------------------------------------------------------------------------
Pose toPose(const geometry_msgs::Pose& msg);
Pose toPose(const geometry_msgs::Transform& msg);
geometry_msgs::Pose toPoseMsg(const Pose& T);
geometry_msgs::Transform toTransformMsg(const Pose& T);
/// T_parent_child as tf2 wants it: header.frame_id = parent, child_frame_id = child.
geometry_msgs::TransformStamped toTransformStamped(const Pose& T_parent_child, const std::string& parent,
                                                   const std::string& child, const ros::Time& stamp);

/// Covariance in ROS order (x, y, z, rotation about x, y, z), [m^2, rad^2].
struct PoseWithCovariance {
  Pose pose = Pose::Identity();
  Matrix6d covariance = Matrix6d::Zero();
};
PoseWithCovariance toPoseWithCovariance(const geometry_msgs::PoseWithCovariance& msg);
geometry_msgs::PoseWithCovariance toPoseWithCovarianceMsg(const PoseWithCovariance& p);

/// The constant body twist (linear [m/s] and angular [rad/s] velocity in the moving frame) that
/// makes the move T_old_new in period_s: the SE(3) logarithm of the move over the period.
geometry_msgs::Twist toTwistMsg(const Pose& T_old_new, double period_s);
/// The move T_old_new a constant body twist makes in dt_s: the SE(3) exponential.
Pose toPose(const geometry_msgs::Twist& twist, double dt_s);

/// Fails when the message has a non-finite value or a quaternion far from unit length
/// (a zero quaternion, as sent by an uninitialised message, is the common case).
Status checkPoseMsg(const geometry_msgs::Pose& msg);

// ---- cameras -----------------------------------------------------------------------------------
CameraInfo toCameraInfo(const sensor_msgs::CameraInfo& msg);
sensor_msgs::CameraInfo toCameraInfoMsg(const CameraInfo& info, const std_msgs::Header& header);

// ---- images ------------------------------------------------------------------------------------
/// The image as a cv::Mat in the requested encoding (e.g. "mono8", "bgr8"; "" keeps the message's).
/// The Mat shares no memory with the message. Fails with cv_bridge's reason on an unsupported
/// encoding or a malformed message (data size not matching step * height).
Result<cv::Mat> toCvImage(const sensor_msgs::Image& msg, const std::string& encoding = "");
/// A camera image as the perception nodes take it: mono8 stays mono8, bgr8 / rgb8 / bgra8 / rgba8
/// become bgr8; any other encoding (e.g. mono16, bayer) fails naming it and the ones accepted.
Result<cv::Mat> toMono8OrBgr8(const sensor_msgs::Image& msg);
/// Fails when the image has more than max_image_px pixels (0: no limit), naming its size and the
/// limit: a node's max_image_px parameter refuses a huge image at once, before it exhausts the
/// node's memory or time.
Status checkImageSize(const sensor_msgs::Image& msg, std::int64_t max_image_px);
sensor_msgs::Image toImageMsg(const cv::Mat& image, const std::string& encoding, const std_msgs::Header& header);

// ---- point clouds ------------------------------------------------------------------------------
/// Fails when the cloud lacks x, y, z (or rgb) fields or its data size is inconsistent.
Result<pcl::PointCloud<pcl::PointXYZ>> toPcl(const sensor_msgs::PointCloud2& msg);
Result<pcl::PointCloud<pcl::PointXYZRGB>> toPclRgb(const sensor_msgs::PointCloud2& msg);
sensor_msgs::PointCloud2 toPointCloud2(const pcl::PointCloud<pcl::PointXYZ>& cloud, const std_msgs::Header& header);
sensor_msgs::PointCloud2 toPointCloud2(const pcl::PointCloud<pcl::PointXYZRGB>& cloud, const std_msgs::Header& header);

}  // namespace planetary_perception::glue
