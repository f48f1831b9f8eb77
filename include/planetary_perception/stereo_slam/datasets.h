// Stereo datasets for evaluation: the EuRoC ASL layout (mav0/cam0, mav0/cam1 with sensor.yaml:
// pinhole intrinsics, radial-tangential distortion, T_BS; ground truth of the body frame in
// mav0/state_groundtruth_estimate0/data.csv), rectified here with cv::stereoRectify; the KITTI
// odometry layout (sequences/NN/image_0, image_1, calib.txt, times.txt; poses/NN.txt); the world's
// sequences are EuRoC folders already rectified (zero distortion, identity relative rotation).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "planetary_perception/common/camera_model.h"
#include "planetary_perception/common/result.h"
#include "planetary_perception/stereo_slam/trajectory.h"

namespace planetary_perception::stereo_slam {

struct StereoImages {
  std::int64_t stamp_ns;
  cv::Mat left, right;  ///< rectified, CV_8UC1
};

class StereoDataset {
 public:
  virtual ~StereoDataset() = default;
  virtual std::string name() const = 0;
  virtual std::size_t size() const = 0;
  /// Frame i, rectified; fails naming the file that could not be read.
  virtual Result<StereoImages> frame(std::size_t i) const = 0;
  /// The rectified pair.
  virtual const StereoCamera& camera() const = 0;
  /// Ground truth of the rectified left optical frame (empty when the dataset has none), in the
  /// dataset's world frame.
  virtual const Trajectory& groundTruth() const = 0;
};

/// EuRoC ASL folder (the one that holds mav0/). Ground truth: the body pose per stamp composed with
/// the left camera's T_BS and the rectification rotation, so that it is the rectified left camera's.
Result<std::unique_ptr<StereoDataset>> openEuroc(const std::string& folder);
/// KITTI odometry: folder holding image_0/, image_1/, calib.txt, times.txt (a sequence folder);
/// poses file optional (poses/NN.txt beside sequences/, or given).
Result<std::unique_ptr<StereoDataset>> openKitti(const std::string& sequence_folder,
                                                 const std::string& poses_file = "");
/// Either of the above, by what the folder holds.
Result<std::unique_ptr<StereoDataset>> openDataset(const std::string& folder);

}  // namespace planetary_perception::stereo_slam
