#include "planetary_perception/segmentation/segmenter.h"

#include <cstdint>
#include <filesystem>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/edge_filter.hpp>

namespace planetary_perception::segmentation {

Result<Segmenter> Segmenter::load(const std::string& onnx_path) {
  using R = Result<Segmenter>;
  const std::string meta_path = std::filesystem::path(onnx_path).replace_extension(".yaml").string();
  if (!std::filesystem::is_regular_file(onnx_path)) return R::failure(onnx_path + ": no such model file");
  Segmenter s;
  s.path_ = onnx_path;
  try {
    const YAML::Node meta = YAML::LoadFile(meta_path);
    s.classes_ = meta["classes"].as<std::vector<std::string>>();
    const auto stride = meta["stride"].as<std::vector<int>>();  // [height, width]
    if (stride.size() != 2 || stride[0] < 1 || stride[1] < 1)
      return R::failure(meta_path + ": stride must be [h, w] >= 1");
    s.stride_ = cv::Size(stride[1], stride[0]);
    if (meta["input_width"]) s.input_width_ = meta["input_width"].as<int>();
    if (s.input_width_ < 0) return R::failure(meta_path + ": input_width must be >= 0 (0: the image's own width)");
    if (meta["top_connected"]) s.top_connected_ = meta["top_connected"].as<std::vector<std::string>>();
    if (const YAML::Node r = meta["edge_refinement"]) {
      s.refinement_.radius = r["radius"].as<int>();
      if (r["eps"]) s.refinement_.eps = r["eps"].as<double>();
      if (r["at_working_width"]) s.refinement_.at_working_width = r["at_working_width"].as<bool>();
      if (!s.refinement_.usable())
        return R::failure(meta_path + ": edge_refinement needs radius >= 0 (0: none) and eps > 0");
    }
  } catch (const YAML::Exception& e) {
    return R::failure(meta_path + ": cannot read the model's classes and stride (" + e.msg + ")");
  }
  if (s.classes_.size() < 2) return R::failure(meta_path + ": a model needs at least two classes");
  for (const std::string& name : s.top_connected_)
    if (s.classIndex(name) < 0) return R::failure(meta_path + ": top_connected names '" + name + "', not a class");
  try {
    s.net_ = cv::dnn::readNetFromONNX(onnx_path);
  } catch (const cv::Exception& e) {
    return R::failure(onnx_path + ": OpenCV cannot read this ONNX model: " + e.what());
  }
  if (s.net_.empty()) return R::failure(onnx_path + ": OpenCV read an empty network");
  // A forward on one stride-sized greyscale block checks the input channels and the outputs.
  try {
    s.net_.setInput(cv::dnn::blobFromImage(cv::Mat::zeros(s.stride_, CV_32FC1)));
    const cv::Mat out = s.net_.forward();
    if (out.dims != 4 || out.size[1] != static_cast<int>(s.classes_.size()))
      return R::failure(onnx_path + ": the network gives " + std::to_string(out.dims == 4 ? out.size[1] : -1) +
                        " outputs per pixel but " + meta_path + " names " + std::to_string(s.classes_.size()) +
                        " classes");
  } catch (const cv::Exception& e) {
    return R::failure(onnx_path + ": the network does not run on a 1-channel (greyscale) image: " + e.what());
  }
  return R::success(std::move(s));
}

int Segmenter::classIndex(const std::string& name) const {
  for (std::size_t i = 0; i < classes_.size(); ++i)
    if (classes_[i] == name) return static_cast<int>(i);
  return -1;
}

Result<Segmenter::Output> Segmenter::run(const cv::Mat& image) {
  using R = Result<Output>;
  if (image.empty()) return R::failure("empty image");
  cv::Mat grey;
  if (image.type() == CV_8UC1)
    image.convertTo(grey, CV_32F, 1.0 / 255);
  else if (image.type() == CV_8UC3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY), grey.convertTo(grey, CV_32F, 1.0 / 255);
  else if (image.type() == CV_32FC1)
    grey = image;
  else
    return R::failure("unsupported image type (mono8, bgr8 or 32FC1 expected)");
  const cv::Mat guide = grey;  // full resolution, for the edge refinement
  // The network sees objects at the scale it was trained on: resize to its working width.
  const bool resize = input_width_ > 0 && input_width_ != grey.cols;
  if (resize) {
    const cv::Size working(input_width_,
                           std::max(1, cvRound(grey.rows * static_cast<double>(input_width_) / grey.cols)));
    cv::resize(grey, grey, working, 0, 0, working.width < image.cols ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
  // Pad to the stride: the network's output is as large as its input only on multiples of it.
  const int pad_x = (stride_.width - grey.cols % stride_.width) % stride_.width;
  const int pad_y = (stride_.height - grey.rows % stride_.height) % stride_.height;
  cv::Mat padded;
  cv::copyMakeBorder(grey, padded, 0, pad_y, 0, pad_x, cv::BORDER_REFLECT_101);
  cv::Mat out;
  try {
    net_.setInput(cv::dnn::blobFromImage(padded));
    out = net_.forward();
  } catch (const cv::Exception& e) {
    return R::failure(path_ + ": inference failed: " + e.what());
  }
  Output result;
  const cv::Rect crop(0, 0, grey.cols, grey.rows);
  for (int c = 0; c < out.size[1]; ++c) {
    const cv::Mat p = cv::Mat(out.size[2], out.size[3], CV_32F, out.ptr<float>(0, c))(crop);
    // A view of the network's output is enough when the resize below copies it anyway.
    result.probabilities.push_back(resize ? p : p.clone());
  }
  const bool refine = refinement_.radius > 0;
  const bool refine_at_working_width = refine && (refinement_.at_working_width || !resize);
  if (refine_at_working_width) refineEdges(result.probabilities, grey, refinement_.radius, refinement_.eps);
  // Bilinear weights are the same for every class: the probabilities still sum to 1.
  if (resize)
    for (cv::Mat& p : result.probabilities) cv::resize(p, p, image.size(), 0, 0, cv::INTER_LINEAR);
  if (refine && !refine_at_working_width)
    refineEdges(result.probabilities, guide,
                std::max(1, cvRound(refinement_.radius * static_cast<double>(image.cols) / grey.cols)),
                refinement_.eps);
  result.labels = cv::Mat::zeros(image.size(), CV_8UC1);
  cv::Mat best = result.probabilities[0].clone();
  for (std::size_t c = 1; c < result.probabilities.size(); ++c) {
    const cv::Mat better = result.probabilities[c] > best;
    result.probabilities[c].copyTo(best, better);
    result.labels.setTo(static_cast<int>(c), better);
  }
  if (apply_top_connected_)
    for (const std::string& name : top_connected_) keepTopConnected(result, classIndex(name));
  return R::success(std::move(result));
}

void Segmenter::refineEdges(std::vector<cv::Mat>& probabilities, const cv::Mat& guide, int radius_px, double eps) {
  if (probabilities.empty() || radius_px < 1) return;
  // The guide's local statistics once, for every class. The filter is linear and keeps constants,
  // so the last class is 1 minus the others, filtered or not.
  const cv::Ptr<cv::ximgproc::GuidedFilter> filter = cv::ximgproc::createGuidedFilter(guide, radius_px, eps);
  cv::Mat& last = probabilities.back();
  last.setTo(1);
  for (std::size_t c = 0; c + 1 < probabilities.size(); ++c) {
    cv::Mat filtered;  // its own buffer: OpenCV does not document filtering in place
    filter->filter(probabilities[c], filtered);
    probabilities[c] = filtered;
    last -= filtered;
  }
  // The local linear model can overshoot [0, 1]: clamp at 0 and renormalise.
  cv::Mat sum = cv::Mat::zeros(last.size(), CV_32F);
  for (cv::Mat& p : probabilities) {
    cv::max(p, 0, p);
    sum += p;
  }
  cv::max(sum, 1e-6, sum);
  for (cv::Mat& p : probabilities) cv::divide(p, sum, p);
}

void Segmenter::keepTopConnected(Output& output, int class_index) {
  const int classes = static_cast<int>(output.probabilities.size());
  if (class_index < 0 || class_index >= classes || output.labels.empty()) return;  // nothing to keep
  cv::Mat ids;
  const int n = cv::connectedComponents(output.labels == class_index, ids, 8, CV_32S);
  std::vector<bool> keep(static_cast<std::size_t>(n), false);
  for (int x = 0; x < ids.cols; ++x) keep[static_cast<std::size_t>(ids.at<int>(0, x))] = true;
  for (int y = 0; y < ids.rows; ++y) {
    const int* id = ids.ptr<int>(y);
    for (int x = 0; x < ids.cols; ++x) {
      if (id[x] == 0 || keep[static_cast<std::size_t>(id[x])]) continue;
      // The class is impossible here: its probability goes to the others in proportion.
      float& p = output.probabilities[static_cast<std::size_t>(class_index)].at<float>(y, x);
      const float rest = 1.0f - p;
      p = 0;
      int best = -1;
      for (int c = 0; c < classes; ++c) {
        if (c == class_index) continue;
        float& q = output.probabilities[static_cast<std::size_t>(c)].at<float>(y, x);
        q = rest > 0 ? q / rest : 1.0f / static_cast<float>(classes - 1);
        if (best < 0 || q > output.probabilities[static_cast<std::size_t>(best)].at<float>(y, x)) best = c;
      }
      output.labels.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(best);
    }
  }
}

cv::Mat Segmenter::mask(const Output& output, int class_index, double threshold, int min_blob_px) {
  cv::Mat m = output.probabilities.at(static_cast<std::size_t>(class_index)) >= threshold;
  if (min_blob_px <= 1) return m;
  cv::Mat ids, stats, centroids;
  const int n = cv::connectedComponentsWithStats(m, ids, stats, centroids, 8, CV_32S);
  for (int i = 1; i < n; ++i)
    if (stats.at<int>(i, cv::CC_STAT_AREA) < min_blob_px) m.setTo(0, ids == i);
  return m;
}

}  // namespace planetary_perception::segmentation

namespace planetary_perception::segmentation {

cv::Mat Segmenter::overlay(const cv::Mat& image, const cv::Mat& labels, double alpha) {
  // Class 0 (sand, terrain) green, 1 (rock, sky) blue, 2 (tube) red, then yellow and magenta.
  static const cv::Vec3b colours[] = {{60, 200, 60}, {220, 90, 30}, {40, 40, 230}, {40, 200, 230}, {200, 60, 200}};
  cv::Mat base, paint(labels.size(), CV_8UC3);
  if (image.channels() == 1)
    cv::cvtColor(image, base, cv::COLOR_GRAY2BGR);
  else
    base = image;
  for (int y = 0; y < labels.rows; ++y)
    for (int x = 0; x < labels.cols; ++x) paint.at<cv::Vec3b>(y, x) = colours[labels.at<std::uint8_t>(y, x) % 5];
  cv::Mat blended;
  cv::addWeighted(base, 1.0 - alpha, paint, alpha, 0.0, blended);
  return blended;
}

}  // namespace planetary_perception::segmentation
