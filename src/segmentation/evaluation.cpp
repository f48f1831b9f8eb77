#include "planetary_perception/segmentation/evaluation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "planetary_perception/common/labels.h"

namespace planetary_perception::segmentation {

void Confusion::add(const cv::Mat& truth, const cv::Mat& predicted) {
  CV_Assert(truth.type() == CV_8UC1 && predicted.type() == CV_8UC1 && truth.size() == predicted.size());
  for (int y = 0; y < truth.rows; ++y) {
    const std::uint8_t* t = truth.ptr<std::uint8_t>(y);
    const std::uint8_t* p = predicted.ptr<std::uint8_t>(y);
    for (int x = 0; x < truth.cols; ++x)
      if (t[x] < n_ && p[x] < n_) ++counts_[static_cast<std::size_t>(t[x]) * n_ + p[x]];
  }
}

double Confusion::iou(int k) const {
  std::int64_t fp = 0, fn = 0;
  for (int j = 0; j < n_; ++j)
    if (j != k) fp += at(j, k), fn += at(k, j);
  const std::int64_t tp = at(k, k);
  if (tp + fp + fn == 0) return std::numeric_limits<double>::quiet_NaN();
  return static_cast<double>(tp) / static_cast<double>(tp + fp + fn);
}

double Confusion::pixelAccuracy() const {
  std::int64_t correct = 0, total = 0;
  for (int i = 0; i < n_; ++i)
    for (int j = 0; j < n_; ++j) (i == j ? correct : total) += at(i, j);
  total += correct;
  return total ? static_cast<double>(correct) / static_cast<double>(total) : std::numeric_limits<double>::quiet_NaN();
}

Result<cv::Mat> groundTruth(const cv::Mat& source, LabelFormat format, const std::vector<std::string>& classes) {
  if (source.empty() || source.type() != CV_8UC1) return Result<cv::Mat>::failure("labels must be a mono8 image");
  // Source value -> class name.
  std::map<int, std::string> names;
  if (format == LabelFormat::kWorld) {
    const bool sky_model = std::find(classes.begin(), classes.end(), "sky") != classes.end();
    names = {{labels::kSand, sky_model ? "terrain" : "sand"},
             {labels::kRock, sky_model ? "terrain" : "rock"},
             {labels::kTube, sky_model ? "terrain" : "tube"},
             {labels::kSky, "sky"}};
  } else {
    names = {{0, "sand"}, {2, "sand"}, {1, "rock"}, {3, "rock"}};
  }
  std::vector<std::uint8_t> lut(256, kIgnore);
  for (const auto& [value, name] : names) {
    const auto it = std::find(classes.begin(), classes.end(), name);
    if (it != classes.end()) lut[value] = static_cast<std::uint8_t>(it - classes.begin());
  }
  for (std::size_t k = 0; k < classes.size(); ++k) {
    bool labelled = false;
    for (const auto& [value, name] : names) labelled = labelled || name == classes[k];
    if (!labelled && !(format == LabelFormat::kAi4Mars && classes[k] == "tube"))
      return Result<cv::Mat>::failure("these labels have no class '" + classes[k] + "'");
  }
  cv::Mat out;
  cv::LUT(source, cv::Mat(1, 256, CV_8UC1, lut.data()), out);
  return Result<cv::Mat>::success(out);
}

}  // namespace planetary_perception::segmentation
