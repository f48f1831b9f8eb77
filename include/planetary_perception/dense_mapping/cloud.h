// Dense points from a keyframe's disparity (the dense-mapping paper's Eq. 6 and 7), and point
// cloud files. Clouds are PCL's XYZRGB; a grey image gives grey points.
#pragma once

#include <string>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <opencv2/core.hpp>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/common/se3.h"

namespace planetary_perception::dense_mapping {

using Point = pcl::PointXYZRGB;
using Cloud = pcl::PointCloud<Point>;

struct CloudOptions {
  int stride = 2;            ///< every stride-th pixel along u and v
  double min_depth_m = 0.3;  ///< points nearer or farther are left out (far ones: depth error grows with Z^2)
  double max_depth_m = 12.0;
  std::string problem() const;
};

/// The points of a rectified left view in its optical frame: Z = fx b / d (d corrected for the
/// cameras' cx difference), X = (u - cx) Z / fx, Y = (v - cy) Z / fy (Eq. 6). disparity: CV_32FC1
/// (<= 0 or not finite: unknown); image: CV_8UC1 or CV_8UC3 (BGR) of the same size, the colour.
Cloud disparityToCloud(const cv::Mat& disparity, const cv::Mat& image, const StereoCamera& camera,
                       const CloudOptions& options);

/// The cloud moved by T (Eq. 7: p_map = T_map_cam p_cam).
Cloud transformed(const Cloud& cloud, const Pose& T);

/// .pcd (binary) or .ply (binary), by the path's extension; fails naming the path and why.
Status writeCloud(const Cloud& cloud, const std::string& path);
/// .pcd or .ply with at least x, y, z (colour 0 when the file has none).
Result<Cloud> readCloud(const std::string& path);

}  // namespace planetary_perception::dense_mapping
