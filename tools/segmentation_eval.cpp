// segmentation_eval: scores a segmentation model on a labelled folder (the formats of
// segmentation::labelledFolder). Prints the confusion matrix, per-class IoU and pixel accuracy;
// writes overlays with --overlays.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/segmentation/evaluation.h"
#include "planetary_perception/segmentation/segmenter.h"

namespace pp = planetary_perception;
namespace seg = planetary_perception::segmentation;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  std::string model, data, overlays;
  int max_images = 0, folds = 1, fold = 0;
  bool raw = false;
  pp::CommandLine cli("segmentation_eval",
                      "Scores a segmentation model (ONNX + YAML) on a labelled folder: a capture dataset of the\n"
                      "synthetic world (index.yaml), world_horizon_views (index.csv image,labels), AI4Mars\n"
                      "(index.csv image,mask: bedrock and big rock = rock, soil and sand = sand) or a MarsScapes\n"
                      "panorama (<name>_color.png: sky / terrain, cut into square tiles). Prints the confusion\n"
                      "matrix, per-class IoU, pixel accuracy and time per image.");
  cli.option("model", model, "model .onnx", true);
  cli.option("data", data, "labelled folder", true);
  cli.option("overlays", overlays, "write prediction overlays here");
  cli.option("max-images", max_images, "score at most this many images (0: all)");
  cli.option("folds", folds, "with --fold: score only one fold, as the training script splits a folder");
  cli.option("fold", fold, "the fold to score (0 .. folds - 1)");
  cli.flag("raw", raw,
           "the network alone: without the model's top_connected classes (sky reaching the top row) and "
           "edge_refinement");
  int edge_radius = 0;
  double edge_eps = 0;
  cli.option("edge-radius", edge_radius,
             "edge refinement's radius in working-width pixels, over the model's (0: none)");
  cli.option("edge-eps", edge_eps, "edge refinement's eps, over the model's");
  std::string edge_at;
  cli.option("edge-at", edge_at,
             "where the edge refinement filters, over the model's: working (before the resize to the image) or "
             "full (after it)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  auto fail = [&cli](const std::string& what, int code) { return cli.fail(what, code); };
  auto segmenter = seg::Segmenter::load(model);
  if (!segmenter) return fail(segmenter.error(), 2);
  segmenter.value().setTopConnected(!raw);
  seg::Segmenter::EdgeRefinement refinement = raw ? seg::Segmenter::EdgeRefinement{} : segmenter->edgeRefinement();
  if (cli.given("edge-radius")) refinement.radius = edge_radius;
  if (cli.given("edge-eps")) refinement.eps = edge_eps;
  if (cli.given("edge-at")) {
    if (edge_at != "working" && edge_at != "full") return fail("--edge-at must be working or full, not " + edge_at, 2);
    refinement.at_working_width = edge_at == "working";
  }
  if (!refinement.usable()) return fail("need --edge-radius >= 0 and --edge-eps > 0", 2);
  segmenter.value().setEdgeRefinement(refinement);
  auto listed = seg::labelledFolder(data, folds, fold);
  if (!listed) return fail(listed.error(), 2);
  std::vector<seg::LabelledImage> items = *listed;
  if (max_images > 0 && static_cast<int>(items.size()) > max_images) items.resize(max_images);
  if (!overlays.empty()) fs::create_directories(overlays);

  const auto& classes = segmenter->classes();
  seg::Confusion confusion(static_cast<int>(classes.size()));
  double seconds = 0;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const auto pair = seg::readLabelled(items[i], classes);
    if (!pair) return fail(pair.error(), 2);
    const cv::Mat& image = pair->image;
    const auto t0 = std::chrono::steady_clock::now();
    const auto out = segmenter.value().run(image);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!out) return fail(items[i].image + ": " + out.error(), 1);
    confusion.add(pair->truth, out->labels);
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
