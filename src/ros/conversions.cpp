#include "planetary_perception/ros/conversions.h"

#include <cmath>

#include <cv_bridge/cv_bridge.h>
#include <pcl_conversions/pcl_conversions.h>

namespace planetary_perception::glue {

Pose toPose(const geometry_msgs::Pose& msg) {
  const Eigen::Quaterniond q(msg.orientation.w, msg.orientation.x, msg.orientation.y, msg.orientation.z);
  return makePose(q, Eigen::Vector3d(msg.position.x, msg.position.y, msg.position.z));
}

Pose toPose(const geometry_msgs::Transform& msg) {
  const Eigen::Quaterniond q(msg.rotation.w, msg.rotation.x, msg.rotation.y, msg.rotation.z);
  return makePose(q, Eigen::Vector3d(msg.translation.x, msg.translation.y, msg.translation.z));
}

geometry_msgs::Pose toPoseMsg(const Pose& T) {
  const Eigen::Quaterniond q(T.linear());
  geometry_msgs::Pose msg;
  msg.position.x = T.translation().x();
  msg.position.y = T.translation().y();
  msg.position.z = T.translation().z();
  msg.orientation.w = q.w();
  msg.orientation.x = q.x();
  msg.orientation.y = q.y();
  msg.orientation.z = q.z();
  return msg;
}

geometry_msgs::Transform toTransformMsg(const Pose& T) {
  const geometry_msgs::Pose p = toPoseMsg(T);
  geometry_msgs::Transform msg;
  msg.translation.x = p.position.x;
  msg.translation.y = p.position.y;
  msg.translation.z = p.position.z;
  msg.rotation = p.orientation;
  return msg;
}

geometry_msgs::TransformStamped toTransformStamped(const Pose& T_parent_child, const std::string& parent,
                                                   const std::string& child, const ros::Time& stamp) {
  geometry_msgs::TransformStamped msg;
  msg.header.stamp = stamp;
  msg.header.frame_id = parent;
  msg.child_frame_id = child;
  msg.transform = toTransformMsg(T_parent_child);
  return msg;
}

PoseWithCovariance toPoseWithCovariance(const geometry_msgs::PoseWithCovariance& msg) {
  PoseWithCovariance p;
  p.pose = toPose(msg.pose);
  p.covariance = Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(msg.covariance.data());
  return p;
}

geometry_msgs::PoseWithCovariance toPoseWithCovarianceMsg(const PoseWithCovariance& p) {
  geometry_msgs::PoseWithCovariance msg;
  msg.pose = toPoseMsg(p.pose);
  Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(msg.covariance.data()) = p.covariance;
  return msg;
}

namespace {

/// V of the SE(3) exponential (t = V v for the rotation vector w): I + (1 - cos) / th^2 W + (th - sin) / th^3 W^2.
Eigen::Matrix3d se3V(const Eigen::Vector3d& w) {
  const double th = w.norm();
  const Eigen::Matrix3d W = skew(w);
  if (th < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * W + W * W / 6.0;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(th)) / (th * th) * W +
         (th - std::sin(th)) / (th * th * th) * W * W;
}

}  // namespace

geometry_msgs::Twist toTwistMsg(const Pose& T_old_new, double period_s) {
  const Eigen::Vector3d w = logSO3(T_old_new.linear());
  const Eigen::Vector3d v = se3V(w).inverse() * T_old_new.translation();
  geometry_msgs::Twist msg;
  msg.linear.x = v.x() / period_s;
  msg.linear.y = v.y() / period_s;
  msg.linear.z = v.z() / period_s;
  msg.angular.x = w.x() / period_s;
  msg.angular.y = w.y() / period_s;
  msg.angular.z = w.z() / period_s;
  return msg;
}

Pose toPose(const geometry_msgs::Twist& twist, double dt_s) {
  const Eigen::Vector3d w = dt_s * Eigen::Vector3d(twist.angular.x, twist.angular.y, twist.angular.z);
  const Eigen::Vector3d v = dt_s * Eigen::Vector3d(twist.linear.x, twist.linear.y, twist.linear.z);
  return makePose(expSO3(w), se3V(w) * v);
}

Status checkPoseMsg(const geometry_msgs::Pose& msg) {
  const auto& o = msg.orientation;
  const auto& t = msg.position;
  for (double v : {t.x, t.y, t.z, o.x, o.y, o.z, o.w})
    if (!std::isfinite(v)) return Status::failure("pose has a non-finite value");
  const double n = std::sqrt(o.x * o.x + o.y * o.y + o.z * o.z + o.w * o.w);
  if (std::abs(n - 1.0) > 1e-3)
    return Status::failure("pose orientation is not a unit quaternion (norm " + std::to_string(n) + ")");
  return okStatus();
}

CameraInfo toCameraInfo(const sensor_msgs::CameraInfo& msg) {
  CameraInfo info;
  info.camera_name = msg.header.frame_id;
  info.width = static_cast<int>(msg.width);
  info.height = static_cast<int>(msg.height);
  info.distortion_model = msg.distortion_model;
  info.D = msg.D;
  info.K = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(msg.K.data());
  info.R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(msg.R.data());
  info.P = Eigen::Map<const Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(msg.P.data());
  return info;
}

sensor_msgs::CameraInfo toCameraInfoMsg(const CameraInfo& info, const std_msgs::Header& header) {
  sensor_msgs::CameraInfo msg;
  msg.header = header;
  msg.width = static_cast<uint32_t>(info.width);
  msg.height = static_cast<uint32_t>(info.height);
  msg.distortion_model = info.distortion_model;
  msg.D = info.D;
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(msg.K.data()) = info.K;
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(msg.R.data()) = info.R;
  Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(msg.P.data()) = info.P;
  return msg;
}

Result<cv::Mat> toCvImage(const sensor_msgs::Image& msg, const std::string& encoding) {
  if (msg.height == 0 || msg.width == 0) return Result<cv::Mat>::failure("image is empty (0 x 0)");
  if (msg.step < msg.width || msg.data.size() != static_cast<std::size_t>(msg.step) * msg.height)
    return Result<cv::Mat>::failure("image data has " + std::to_string(msg.data.size()) + " bytes, expected step " +
                                    std::to_string(msg.step) + " x height " + std::to_string(msg.height));
  try {
    // toCvCopy: the core may keep the Mat after the message is gone.
    return Result<cv::Mat>::success(cv_bridge::toCvCopy(msg, encoding)->image);
  } catch (const cv_bridge::Exception& e) {
    return Result<cv::Mat>::failure("cannot convert image with encoding '" + msg.encoding + "' to '" + encoding +
                                    "': " + e.what());
  } catch (const cv::Exception& e) {
    return Result<cv::Mat>::failure("cannot convert image with encoding '" + msg.encoding + "': " + e.what());
  }
}

Result<cv::Mat> toMono8OrBgr8(const sensor_msgs::Image& msg) {
  namespace enc = sensor_msgs::image_encodings;
  const std::string& e = msg.encoding;
  if (e != enc::MONO8 && e != enc::BGR8 && e != enc::RGB8 && e != enc::BGRA8 && e != enc::RGBA8)
    return Result<cv::Mat>::failure("encoding '" + e + "' is not supported (mono8, bgr8, rgb8, bgra8, rgba8)");
  return toCvImage(msg, e == enc::MONO8 ? enc::MONO8 : enc::BGR8);
}

Status checkImageSize(const sensor_msgs::Image& msg, std::int64_t max_image_px) {
  const std::int64_t pixels = static_cast<std::int64_t>(msg.width) * msg.height;
  if (max_image_px > 0 && pixels > max_image_px)
    return Status::failure("image is " + std::to_string(msg.width) + "x" + std::to_string(msg.height) + " (" +
                           std::to_string(pixels) + " px), more than max_image_px (" + std::to_string(max_image_px) +
                           ")");
  return okStatus();
}

sensor_msgs::Image toImageMsg(const cv::Mat& image, const std::string& encoding, const std_msgs::Header& header) {
  sensor_msgs::Image msg;
  cv_bridge::CvImage(header, encoding, image).toImageMsg(msg);
  return msg;
}

namespace {

template <typename PointT>
Result<pcl::PointCloud<PointT>> fromCloudMsg(const sensor_msgs::PointCloud2& msg, std::vector<std::string> fields) {
  using R = Result<pcl::PointCloud<PointT>>;
  for (const std::string& name : fields) {
    bool found = false;
    for (const auto& f : msg.fields) found = found || f.name == name;
    if (!found) return R::failure("point cloud has no '" + name + "' field");
  }
  if (msg.data.size() != static_cast<std::size_t>(msg.row_step) * msg.height ||
      static_cast<std::size_t>(msg.point_step) * msg.width > msg.row_step)
    return R::failure("point cloud data size " + std::to_string(msg.data.size()) + " does not match row_step " +
                      std::to_string(msg.row_step) + " x height " + std::to_string(msg.height));
  pcl::PointCloud<PointT> cloud;
  pcl::fromROSMsg(msg, cloud);
  return R::success(std::move(cloud));
}

template <typename PointT>
sensor_msgs::PointCloud2 toCloudMsg(const pcl::PointCloud<PointT>& cloud, const std_msgs::Header& header) {
  sensor_msgs::PointCloud2 msg;
  pcl::toROSMsg(cloud, msg);
  msg.header = header;
  return msg;
}

}  // namespace

Result<pcl::PointCloud<pcl::PointXYZ>> toPcl(const sensor_msgs::PointCloud2& msg) {
  return fromCloudMsg<pcl::PointXYZ>(msg, {"x", "y", "z"});
}

Result<pcl::PointCloud<pcl::PointXYZRGB>> toPclRgb(const sensor_msgs::PointCloud2& msg) {
  return fromCloudMsg<pcl::PointXYZRGB>(msg, {"x", "y", "z", "rgb"});
}

sensor_msgs::PointCloud2 toPointCloud2(const pcl::PointCloud<pcl::PointXYZ>& cloud, const std_msgs::Header& header) {
  return toCloudMsg(cloud, header);
}

sensor_msgs::PointCloud2 toPointCloud2(const pcl::PointCloud<pcl::PointXYZRGB>& cloud, const std_msgs::Header& header) {
  return toCloudMsg(cloud, header);
}

}  // namespace planetary_perception::glue
