#include "planetary_perception/segmentation/evaluation.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include <yaml-cpp/yaml.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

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
  if (format == LabelFormat::kMarsScapes) {
    if (source.empty() || source.type() != CV_8UC3) return Result<cv::Mat>::failure("MarsScapes labels must be bgr8");
    const auto sky = std::find(classes.begin(), classes.end(), "sky"),
               terrain = std::find(classes.begin(), classes.end(), "terrain");
    if (sky == classes.end() || terrain == classes.end())
      return Result<cv::Mat>::failure("MarsScapes labels give sky and terrain only");
    cv::Mat out(source.size(), CV_8UC1, cv::Scalar(static_cast<int>(terrain - classes.begin())));
    cv::Mat is_sky, unlabelled, grey;
    cv::inRange(source, cv::Scalar(19, 56, 34), cv::Scalar(19, 56, 34), is_sky);
    cv::inRange(source, cv::Scalar(0, 0, 0), cv::Scalar(0, 0, 0), unlabelled);
    cv::inRange(source, cv::Scalar(128, 128, 128), cv::Scalar(128, 128, 128), grey);
    out.setTo(static_cast<int>(sky - classes.begin()), is_sky);
    out.setTo(kIgnore, unlabelled | grey);
    return Result<cv::Mat>::success(out);
  }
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

namespace {

namespace fs = std::filesystem;
using Items = std::vector<LabelledImage>;

Result<Items> csvFolder(const std::string& folder) {
  std::ifstream in(folder + "/index.csv");
  std::string line;
  if (!std::getline(in, line)) return Result<Items>::failure(folder + "/index.csv: cannot read");
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string h; std::getline(hs, h, ',');) header.push_back(h);
  const auto column = [&](const std::string& name) {
    return static_cast<int>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const int image = column("image"), labels = column("labels"), mask = column("mask");
  const int n = static_cast<int>(header.size());
  if (image == n || (labels == n && mask == n))
    return Result<Items>::failure(folder + "/index.csv: expected a header with image and labels (world values) or " +
                                  "image and mask (AI4Mars) columns");
  const bool ai4mars = labels == n;
  Items items;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream s(line);
    for (std::string c; std::getline(s, c, ',');) cells.push_back(c);
    const int l = ai4mars ? mask : labels;
    if (static_cast<int>(cells.size()) <= std::max(image, l) || cells[l].empty()) continue;
    items.push_back({folder + "/" + cells[image],
                     folder + "/" + cells[l],
                     ai4mars ? LabelFormat::kAi4Mars : LabelFormat::kWorld,
                     {}});
  }
  return Result<Items>::success(items);
}

Result<Items> worldFolder(const std::string& folder) {
  Items items;
  try {
    for (const auto& c : YAML::LoadFile(folder + "/index.yaml")["captures"])
      if (c["labels_left"])
        items.push_back({folder + "/" + c["left"].as<std::string>(),
                         folder + "/" + c["labels_left"].as<std::string>(),
                         LabelFormat::kWorld,
                         {}});
  } catch (const YAML::Exception& e) {
    return Result<Items>::failure(folder + "/index.yaml: " + e.msg);
  }
  return Result<Items>::success(items);
}

Result<Items> marsScapesFolder(const std::string& folder, const std::string& colour) {
  const std::string image = colour.substr(0, colour.size() - std::string("_color.png").size()) + ".png";
  const cv::Mat labels = cv::imread(colour, cv::IMREAD_COLOR);
  if (labels.empty()) return Result<Items>::failure(colour + ": cannot read");
  if (!fs::exists(image)) return Result<Items>::failure(folder + ": no " + image + " beside " + colour);
  // Square tiles as high as the panorama, the last one flush with its right edge.
  Items items;
  const int side = std::min(labels.rows, labels.cols);
  for (int x = 0; x < labels.cols; x += side)
    items.push_back(
        {image, colour, LabelFormat::kMarsScapes, cv::Rect(std::min(x, labels.cols - side), 0, side, labels.rows)});
  return Result<Items>::success(items);
}

}  // namespace

Result<std::vector<LabelledImage>> labelledFolder(const std::string& folder, int folds, int fold) {
  if (folds < 1 || fold < 0 || fold >= folds)
    return Result<Items>::failure("fold " + std::to_string(fold) + " of " + std::to_string(folds) +
                                  ": need 0 <= fold < folds");
  Result<Items> items = Result<Items>::failure(folder + ": no index.yaml (world), index.csv (labelled images, " +
                                               "AI4Mars) or *_color.png (MarsScapes)");
  if (fs::exists(folder + "/index.yaml")) {
    items = worldFolder(folder);
  } else if (fs::exists(folder + "/index.csv")) {
    items = csvFolder(folder);
  } else if (fs::is_directory(folder)) {
    std::vector<std::string> colours;
    for (const auto& e : fs::directory_iterator(folder)) {
      const std::string name = e.path().filename().string();
      if (name.size() > 10 && name.compare(name.size() - 10, 10, "_color.png") == 0)
        colours.push_back(e.path().string());
    }
    std::sort(colours.begin(), colours.end());
    if (!colours.empty()) {
      Items all;
      for (const auto& c : colours) {
        auto tiles = marsScapesFolder(folder, c);
        if (!tiles) return tiles;
        all.insert(all.end(), tiles->begin(), tiles->end());
      }
      items = Result<Items>::success(all);
    }
  }
  if (!items) return items;
  if (items->empty()) return Result<Items>::failure(folder + ": no labelled images");
  Items kept;
  for (std::size_t n = 0; n < items->size(); ++n)
    if (static_cast<int>(n % static_cast<std::size_t>(folds)) == fold) kept.push_back((*items)[n]);
  return Result<Items>::success(kept);
}

Result<LabelledPair> readLabelled(const LabelledImage& item, const std::vector<std::string>& classes) {
  using R = Result<LabelledPair>;
  LabelledPair pair;
  pair.image = cv::imread(item.image, cv::IMREAD_UNCHANGED);
  const cv::Mat labels =
      cv::imread(item.labels, item.format == LabelFormat::kMarsScapes ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE);
  if (pair.image.empty()) return R::failure(item.image + ": cannot read");
  if (labels.empty()) return R::failure(item.labels + ": cannot read");
  if (labels.size() != pair.image.size())
    return R::failure(item.labels + ": its size differs from " + item.image + "'s");
  if (pair.image.channels() == 4) cv::cvtColor(pair.image, pair.image, cv::COLOR_BGRA2BGR);
  auto truth = groundTruth(item.tile.empty() ? labels : labels(item.tile), item.format, classes);
  if (!truth) return R::failure(item.labels + ": " + truth.error());
  pair.truth = *truth;
  if (!item.tile.empty()) pair.image = pair.image(item.tile).clone();
  return R::success(pair);
}

}  // namespace planetary_perception::segmentation
