// Per-pixel classes from a trained network (scripts/train_segmentation.py), run with OpenCV's dnn
// module: rock / sand / tube for depots (the tube-localization paper's FCN), sky / terrain for
// skylines. A model is an ONNX file and a YAML beside it naming its classes, stride and working
// width.
//
// Not thread-safe: one Segmenter per thread (OpenCV's Net keeps state between forwards).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include "planetary_perception/common/result.h"

namespace planetary_perception::segmentation {

class Segmenter {
 public:
  /// Loads model.onnx and model.yaml; refuses a missing or unreadable file, a network that does
  /// not take one greyscale channel, or whose number of outputs differs from its classes, naming
  /// the file and the mismatch.
  static Result<Segmenter> load(const std::string& onnx_path);

  struct Output {
    cv::Mat labels;                      ///< CV_8UC1, index of the most probable class
    std::vector<cv::Mat> probabilities;  ///< one CV_32FC1 per class, summing to 1 per pixel
  };

  /// Any size, mono8, bgr8 or CV_32FC1 in [0, 1]: resized to the model's working width (its
  /// input_width, which keeps objects at the scale the network learnt), padded by reflection to
  /// the network's stride, and the probabilities cropped, resized back to the image's size and
  /// edge-refined (setEdgeRefinement).
  /// Fails on an empty image or another type. Classes the model's YAML lists as top_connected
  /// (sky) are kept only where they connect to the image's top row (see keepTopConnected).
  Result<Output> run(const cv::Mat& image);

  /// Relabels the connected regions of class_index that do not reach the image's top row with
  /// their most probable other class, that class's probability moved to the others. A sky seen
  /// from a rover lies above the terrain and meets the top edge (unless the camera is rolled so
  /// far that the sky meets a side edge only); an over-exposed patch of ground that the network
  /// took for sky does not. An index that names no class leaves the output as it is.
  static void keepTopConnected(Output& output, int class_index);

  /// Applies the model's top_connected classes in run() (default), or not (the network alone).
  void setTopConnected(bool apply) { apply_top_connected_ = apply; }
  const std::vector<std::string>& topConnected() const { return top_connected_; }

  /// Edge refinement: each class's probability guided-filtered (He et al.'s guided filter) by the
  /// greyscale image (at full resolution, or at the working width), then renormalised. The network's boundaries are as
  /// coarse as its working width and its stride; the filter moves them onto the image's edges and smooths probability
  /// blocks that lie inside one smooth region (a patch of sky the network took for ground). radius is in working-width
  /// pixels (scaled to the image's), eps the filter's regularisation (intensities in [0, 1]); radius 0: none.
  /// at_working_width: filter at the working width, by the resized image, before the probabilities are resized to the
  /// input (a fraction of the cost on a large image; the rock network's edges are drawn at that width anyway). From the
  /// model's YAML (edge_refinement: radius, eps, at_working_width).
  struct EdgeRefinement {
    int radius = 0;
    double eps = 1e-3;
    bool at_working_width = false;
    bool usable() const { return radius >= 0 && eps > 0; }
  };
  void setEdgeRefinement(const EdgeRefinement& refinement) { refinement_ = refinement; }
  const EdgeRefinement& edgeRefinement() const { return refinement_; }
  /// The refinement itself: probabilities (CV_32FC1, one per class) filtered in place with guide
  /// (CV_32FC1 or CV_8UC1, their size), radius_px in the image's pixels, then clamped at 0 and
  /// renormalised to sum to 1.
  static void refineEdges(std::vector<cv::Mat>& probabilities, const cv::Mat& guide, int radius_px, double eps);

  /// Pixels whose probability of class_index is at least threshold (0/255), without connected
  /// blobs smaller than min_blob_px.
  static cv::Mat mask(const Output& output, int class_index, double threshold, int min_blob_px = 0);

  /// The image (mono8 or bgr8) blended with one colour per class (bgr8), for display.
  static cv::Mat overlay(const cv::Mat& image, const cv::Mat& labels, double alpha);

  const std::vector<std::string>& classes() const { return classes_; }
  /// Index of a class by name, -1 if the model has none of that name.
  int classIndex(const std::string& name) const;
  cv::Size stride() const { return stride_; }
  /// Width images are resized to before inference; 0: none.
  int inputWidth() const { return input_width_; }

 private:
  Segmenter() = default;
  cv::dnn::Net net_;
  std::vector<std::string> classes_;
  cv::Size stride_{1, 1};  ///< width, height multiples the input needs
  int input_width_ = 0;
  std::vector<std::string> top_connected_;  ///< classes that must reach the top row
  bool apply_top_connected_ = true;
  EdgeRefinement refinement_;
  std::string path_;
};

}  // namespace planetary_perception::segmentation
