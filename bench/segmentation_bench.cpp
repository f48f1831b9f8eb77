// segmentation_bench: inference time of the shipped segmentation models on one thread, at
// 1224x1024 and 2448x2048 (the paper's Grasshopper camera at half and full resolution), against
// SIFT detection on the same 1224x1024 image in the same process (the tube localizer's next step).
#include <cstdio>

#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "bench_util.h"
#include "planetary_perception/common/cli.h"
#include "planetary_perception/segmentation/segmenter.h"
#include "planetary_perception/world/renderer.h"
#include "planetary_perception/world/rigs.h"

namespace pp = planetary_perception;
namespace w = planetary_perception::world;
using pp::bench::median;
using pp::bench::seconds;

int main(int argc, char** argv) {
  std::string models;
  int repeats = 5;
  pp::CommandLine cli("segmentation_bench",
                      "Times the segmentation models (rock_sand_tube.onnx, sky_terrain.onnx in --models) on one\n"
                      "thread at 1224x1024 and 2448x2048 on a rendered depot view, against SIFT detection.");
  cli.option("models", models, "folder with the models", true);
  cli.option("repeats", repeats, "timed repeats per size");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (repeats < 1) return cli.fail("--repeats must be at least 1", 2);
  cv::setNumThreads(1);

  const w::Scene scene = w::generateScene(w::SceneConfig::depot(true, 1));
  const w::Renderer renderer(scene);
  const Eigen::Vector3d tube = scene.T_map_tube->translation();
  const pp::Pose T = w::lookAt(tube + Eigen::Vector3d(0.5, -0.87, 0.8), tube);
  cv::Mat images[2];
  for (int i = 0; i < 2; ++i) {
    const pp::StereoCamera rig = w::makeStereo(*w::rigSpec("grasshopper"), i == 0 ? 0.5 : 1.0);
    images[i] = renderer.render(rig.left(), T, *w::Lighting::lab("all"), {}).image;
  }
  cv::Mat grey;
  cv::cvtColor(images[0], grey, cv::COLOR_BGR2GRAY);
  auto sift = cv::SIFT::create();
  std::vector<cv::KeyPoint> kp;
  std::vector<double> sift_s;
  for (int i = 0; i < repeats; ++i) sift_s.push_back(seconds([&] { sift->detect(grey, kp); }));
  std::printf("segmentation_bench (one thread, synthetic depot view, median of %d)\n", repeats);
  std::printf("  SIFT detection 1224x1024, baseline:    %7.1f ms  (%zu keypoints)\n", 1e3 * median(sift_s), kp.size());
  for (const char* name : {"rock_sand_tube", "sky_terrain"}) {
    auto seg = pp::segmentation::Segmenter::load(models + "/" + name + ".onnx");
    if (!seg) return cli.fail(seg.error(), 1);
    for (const cv::Mat& image : images) {
      seg.value().run(image);  // first run allocates
      std::vector<double> run_s;
      for (int i = 0; i < repeats; ++i) run_s.push_back(seconds([&] { seg.value().run(image); }));
      std::printf("  %-14s %4dx%-4d (working width %d): %7.1f ms  ratio to SIFT %.2f\n", name, image.cols, image.rows,
                  seg->inputWidth(), 1e3 * median(run_s), median(run_s) / median(sift_s));
    }
  }
  return 0;
}
