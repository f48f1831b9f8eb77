#include "planetary_perception/dense_mapping/cloud.h"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <vector>

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

namespace planetary_perception::dense_mapping {

namespace {

namespace fs = std::filesystem;

// Lower-case extension with the dot, "" when none.
std::string extensionOf(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

bool hasField(const pcl::PCLPointCloud2& blob, const std::string& name) {
  for (const auto& f : blob.fields)
    if (f.name == name) return true;
  return false;
}

}  // namespace

std::string CloudOptions::problem() const {
  if (stride < 1) return "stride must be at least 1";
  if (!(min_depth_m >= 0)) return "min_depth_m must be zero or positive";
  if (!(max_depth_m > min_depth_m) || !std::isfinite(max_depth_m))
    return "max_depth_m must be finite and above min_depth_m";
  return "";
}

Cloud disparityToCloud(const cv::Mat& disparity, const cv::Mat& image, const StereoCamera& camera,
                       const CloudOptions& options) {
  if (const std::string p = options.problem(); !p.empty()) throw std::invalid_argument("CloudOptions: " + p);
  CV_Assert(disparity.type() == CV_32FC1);
  CV_Assert((image.type() == CV_8UC1 || image.type() == CV_8UC3) && image.size() == disparity.size());
  const PinholeCamera& cam = camera.left();
  // Z = fx b / (d - dcx): the cx offset and fx b come from the model, so that this matches
  // camera.triangulate without its per-pixel optional and unprojection.
  const double fxb = cam.fx() * camera.baseline();
  const double dcx = camera.disparityFromDepth(std::numeric_limits<double>::infinity());
  const int stride = options.stride;
  std::vector<float> x_over_z;  // (u - cx) / fx per sampled column
  for (int u = 0; u < disparity.cols; u += stride) x_over_z.push_back(static_cast<float>((u - cam.cx()) / cam.fx()));
  const bool grey = image.channels() == 1;

  Cloud cloud;
  cloud.reserve(x_over_z.size() * static_cast<std::size_t>((disparity.rows + stride - 1) / stride));
  for (int v = 0; v < disparity.rows; v += stride) {
    const float* d = disparity.ptr<float>(v);
    const std::uint8_t* px = image.ptr<std::uint8_t>(v);
    const double y_over_z = (v - cam.cy()) / cam.fy();
    for (int i = 0, u = 0; u < disparity.cols; ++i, u += stride) {
      const float du = d[u];
      if (!(du > 0.0f) || !std::isfinite(du)) continue;
      const double z = fxb / (du - dcx);
      // Also rejects d <= dcx (behind or at infinity): z is then negative or infinite.
      if (!(z >= options.min_depth_m && z <= options.max_depth_m)) continue;
      Point p;
      p.x = static_cast<float>(x_over_z[i] * z);
      p.y = static_cast<float>(y_over_z * z);
      p.z = static_cast<float>(z);
      if (grey) {
        p.r = p.g = p.b = px[u];
      } else {
        p.b = px[3 * u];
        p.g = px[3 * u + 1];
        p.r = px[3 * u + 2];
      }
      cloud.push_back(p);
    }
  }
  return cloud;
}

Cloud transformed(const Cloud& cloud, const Pose& T) {
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  Cloud out;
  out.reserve(cloud.size());
  for (const Point& p : cloud) {
    Point q = p;
    q.getVector3fMap() = R * p.getVector3fMap() + t;
    out.push_back(q);
  }
  out.is_dense = cloud.is_dense;
  return out;
}

Status writeCloud(const Cloud& cloud, const std::string& path) {
  const std::string ext = extensionOf(path);
  if (ext != ".pcd" && ext != ".ply")
    return Status::failure(path + ": unknown point cloud extension '" + ext + "' (.pcd or .ply)");
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec))
    return Status::failure(path + ": cannot write it, folder " + parent.string() + " does not exist");
  int rc = -1;
  try {
    // PCL's binary writers refuse an empty cloud; an empty map is still a valid file.
    if (cloud.empty())
      rc = ext == ".pcd" ? pcl::io::savePCDFileASCII(path, cloud) : pcl::io::savePLYFileASCII(path, cloud);
    else
      rc = ext == ".pcd" ? pcl::io::savePCDFileBinary(path, cloud) : pcl::io::savePLYFileBinary(path, cloud);
  } catch (const std::exception& e) {
    return Status::failure(path + ": cannot write it (" + e.what() + ")");
  }
  if (rc != 0) return Status::failure(path + ": cannot write it (not writable?)");
  return okStatus();
}

Result<Cloud> readCloud(const std::string& path) {
  const std::string ext = extensionOf(path);
  if (ext != ".pcd" && ext != ".ply")
    return Result<Cloud>::failure(path + ": unknown point cloud extension '" + ext + "' (.pcd or .ply)");
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return Result<Cloud>::failure(path + ": no such file");
  pcl::PCLPointCloud2 blob;
  int rc = -1;
  try {
    rc = ext == ".pcd" ? pcl::io::loadPCDFile(path, blob) : pcl::io::loadPLYFile(path, blob);
  } catch (const std::exception& e) {
    return Result<Cloud>::failure(path + ": cannot read it as a point cloud (" + e.what() + ")");
  }
  if (rc != 0) return Result<Cloud>::failure(path + ": cannot read it as a point cloud");
  if (!hasField(blob, "x") || !hasField(blob, "y") || !hasField(blob, "z"))
    return Result<Cloud>::failure(path + ": the cloud has no x, y, z fields");
  Cloud cloud;
  if (hasField(blob, "rgb") || hasField(blob, "rgba")) {
    pcl::fromPCLPointCloud2(blob, cloud);
  } else {
    // Through XYZ, so that PCL does not warn about the missing colour field.
    pcl::PointCloud<pcl::PointXYZ> xyz;
    pcl::fromPCLPointCloud2(blob, xyz);
    cloud.reserve(xyz.size());
    for (const auto& q : xyz) {
      Point p;
      p.x = q.x;
      p.y = q.y;
      p.z = q.z;
      p.r = p.g = p.b = 0;
      cloud.push_back(p);
    }
  }
  return Result<Cloud>::success(std::move(cloud));
}

}  // namespace planetary_perception::dense_mapping
