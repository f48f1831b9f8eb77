// Scoring a segmentation against labelled images: confusion matrix, per-class IoU, pixel
// accuracy; ground truth from the world's label images, AI4Mars masks or MarsScapes colour labels,
// read from labelled folders in the same order as scripts/train_segmentation.py reads them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "planetary_perception/common/result.h"

namespace planetary_perception::segmentation {

inline constexpr std::uint8_t kIgnore = 255;

/// Counts of (true class, predicted class) pairs; pixels whose truth is kIgnore do not count.
class Confusion {
 public:
  explicit Confusion(int classes) : n_(classes), counts_(static_cast<std::size_t>(classes) * classes, 0) {}
  /// truth and predicted: CV_8UC1 of one size, values < classes (truth may be kIgnore).
  void add(const cv::Mat& truth, const cv::Mat& predicted);
  std::int64_t at(int truth, int predicted) const { return counts_[static_cast<std::size_t>(truth) * n_ + predicted]; }
  /// TP / (TP + FP + FN) of class k; NaN when the class appears in neither.
  double iou(int k) const;
  /// Correct pixels over counted pixels.
  double pixelAccuracy() const;
  int classes() const { return n_; }

 private:
  int n_;
  std::vector<std::int64_t> counts_;
};

enum class LabelFormat {
  kWorld,       ///< labels::kSand 0, kRock 1, kTube 2, kSky 3
  kAi4Mars,     ///< 0 soil, 1 bedrock, 2 sand, 3 big rock, 255 unlabelled
  kMarsScapes,  ///< bgr8 colours: dark green (34,56,19) sky / far background; black and grey
                ///< (128,128,128, distant mountains) unlabelled; any other colour terrain
};

struct LabelledImage {
  std::string image, labels;  ///< paths
  LabelFormat format = LabelFormat::kWorld;
  cv::Rect tile;  ///< the part of both to use; empty: all
};

/// The labelled images of a folder, in a fixed order:
///   index.yaml               a world capture dataset (left images and labels_left, in capture order)
///   index.csv image,labels   labelled images in the world's label values (world_horizon_views)
///   index.csv image,mask     AI4Mars
///   <name>_color.png         a MarsScapes panorama <name>.png, cut into square tiles left to right
/// With folds > 1, only the items n with n % folds == fold (the training script's held-out fold).
Result<std::vector<LabelledImage>> labelledFolder(const std::string& folder, int folds = 1, int fold = 0);

/// The image and its ground truth in the model's class order (see groundTruth).
struct LabelledPair {
  cv::Mat image, truth;
};
Result<LabelledPair> readLabelled(const LabelledImage& item, const std::vector<std::string>& classes);

/// Ground truth in the model's class order (by class name: sand, rock, tube, terrain, sky), kIgnore
/// where the source has no such class. Fails when the source cannot label one of the classes.
/// source: mono8, or bgr8 for kMarsScapes.
Result<cv::Mat> groundTruth(const cv::Mat& source_labels, LabelFormat format, const std::vector<std::string>& classes);

}  // namespace planetary_perception::segmentation
