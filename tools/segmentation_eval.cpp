// segmentation_eval: scores a segmentation model on a labelled folder: a capture dataset of the
// synthetic world (index.yaml, left images and labels_left) or an AI4Mars folder (index.csv with
// image and mask columns). Prints the confusion matrix, per-class IoU and pixel accuracy; writes
// overlays with --overlays.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/segmentation/evaluation.h"
#include "planetary_perception/segmentation/segmenter.h"
#include "planetary_perception/world/capture_grid.h"

namespace pp = planetary_perception;
namespace seg = planetary_perception::segmentation;
namespace fs = std::filesystem;

namespace {

struct Item {
  std::string image, labels;
};

pp::Result<std::vector<Item>> ai4mars(const std::string& folder) {
  std::ifstream in(folder + "/index.csv");
  std::string line;
  if (!std::getline(in, line) || line.find("image") == std::string::npos || line.find("mask") == std::string::npos)
    return pp::Result<std::vector<Item>>::failure(folder + "/index.csv: expected a header with image and mask columns");
  std::vector<Item> items;
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::string id, image, mask;
    std::getline(s, id, ',');
    std::getline(s, image, ',');
    std::getline(s, mask, ',');
    if (!mask.empty()) items.push_back({folder + "/" + image, folder + "/" + mask});
  }
  return pp::Result<std::vector<Item>>::success(items);
}

}  // namespace

int main(int argc, char** argv) {
  std::string model, data, overlays;
  int max_images = 0;
  pp::CommandLine cli("segmentation_eval",
                      "Scores a segmentation model (ONNX + YAML) on a labelled folder: a capture dataset of the\n"
                      "synthetic world (index.yaml) or AI4Mars (index.csv: bedrock and big rock = rock, soil and\n"
                      "sand = sand). Prints the confusion matrix, per-class IoU and pixel accuracy.");
  cli.option("model", model, "model .onnx", true);
  cli.option("data", data, "labelled folder", true);
  cli.option("overlays", overlays, "write prediction overlays here");
  cli.option("max-images", max_images, "score at most this many images (0: all)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  auto fail = [&cli](const std::string& what, int code) { return cli.fail(what, code); };
  auto segmenter = seg::Segmenter::load(model);
  if (!segmenter) return fail(segmenter.error(), 2);
  std::vector<Item> items;
  seg::LabelFormat format;
  if (fs::exists(data + "/index.yaml")) {
    format = seg::LabelFormat::kWorld;
    const auto ds = pp::world::loadCaptureDataset(data);
    if (!ds) return fail(ds.error(), 2);
    for (const auto& c : ds->captures)
      if (!c.labels_left.empty()) items.push_back({ds->path(c.left), ds->path(c.labels_left)});
  } else if (fs::exists(data + "/index.csv")) {
    format = seg::LabelFormat::kAi4Mars;
    auto list = ai4mars(data);
    if (!list) return fail(list.error(), 2);
    items = *list;
  } else {
    return fail(data + ": neither index.yaml (world) nor index.csv (AI4Mars)", 2);
  }
  if (items.empty()) return fail(data + ": no labelled images", 2);
  if (max_images > 0 && static_cast<int>(items.size()) > max_images) items.resize(max_images);
  if (!overlays.empty()) fs::create_directories(overlays);

  const auto& classes = segmenter->classes();
  seg::Confusion confusion(static_cast<int>(classes.size()));
  double seconds = 0;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const cv::Mat image = cv::imread(items[i].image, cv::IMREAD_UNCHANGED);
    cv::Mat labels = cv::imread(items[i].labels, cv::IMREAD_GRAYSCALE);
    if (image.empty() || labels.empty()) return fail("cannot read " + items[i].image + " or " + items[i].labels, 1);
    const auto truth = seg::groundTruth(labels, format, classes);
    if (!truth) return fail(items[i].labels + ": " + truth.error(), 2);
    const auto t0 = std::chrono::steady_clock::now();
    const auto out = segmenter.value().run(image);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!out) return fail(items[i].image + ": " + out.error(), 1);
    confusion.add(*truth, out->labels);
    if (!overlays.empty())
      cv::imwrite(overlays + "/" + fs::path(items[i].image).stem().string() + "_" + std::to_string(i) + ".png",
                  seg::Segmenter::overlay(image, out->labels, 0.45));
  }
  std::printf("segmentation_eval: %s on %s (%zu images, %.1f ms per image)\n", model.c_str(), data.c_str(),
              items.size(), 1e3 * seconds / items.size());
  std::printf("confusion (rows: truth, columns: predicted), pixels:\n%12s", "");
  for (const auto& c : classes) std::printf(" %12s", c.c_str());
  std::printf("\n");
  for (int t = 0; t < confusion.classes(); ++t) {
    std::printf("%12s", classes[t].c_str());
    for (int p = 0; p < confusion.classes(); ++p) std::printf(" %12lld", static_cast<long long>(confusion.at(t, p)));
    std::printf("\n");
  }
  for (int k = 0; k < confusion.classes(); ++k) std::printf("IoU %-8s %.4f\n", classes[k].c_str(), confusion.iou(k));
  std::printf("pixel accuracy %.4f\n", confusion.pixelAccuracy());
  return 0;
}
