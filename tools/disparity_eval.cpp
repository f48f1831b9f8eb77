// disparity_eval: the accuracy of stereo SLAM's dense disparity (stereo_slam/disparity.h) on a
// Middlebury 2014 pair with ground truth: plain SGBM and BM against the same matchers followed by
// the confidence filter (SSIM of the left image and the warped right one, left-right check), and
// the filtered map with its holes filled along the rows from the background side (SGM's fill), the
// one that can beat the plain matcher under Middlebury's unknown = bad rule. Each matcher runs as
// is and over the full width (computeFullWidthDisparity), with identical settings.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>

#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/stereo_slam/disparity.h"
#include "planetary_perception/stereo_slam/features.h"

namespace fs = std::filesystem;
namespace pp = planetary_perception;
namespace ss = planetary_perception::stereo_slam;

namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// ndisp=... of a Middlebury calib.txt; 0 when absent.
int readNdisp(const fs::path& calib) {
  std::ifstream in(calib);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("ndisp=", 0) == 0) return std::atoi(line.c_str() + 6);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data;
  ss::DisparityOptions matcher;
  ss::ConfidenceOptions confidence;
  ss::HoleFillOptions fill;
  pp::CommandLine cli(
      "disparity_eval",
      "Scores dense disparity on a Middlebury 2014 pair (im0.png, im1.png, calib.txt, disp0GT.pfm,\n"
      "mask0nocc.png): plain SGBM (hh4) and BM, then with the confidence filter, then filtered and\n"
      "hole-filled; each matcher as is and over the full width (same matcher settings throughout).\n"
      "bad 1/2 px count unknown pixels as bad (Middlebury's rule); 'known' columns are over the\n"
      "pixels each map estimates. Pixels: finite truth and mask0nocc != 0 (== 255 with --nonoccluded).");
  cli.option("data", data, "a Middlebury 2014 folder", true);
  cli.option("block-size", matcher.block_size, "matcher block size (odd; BM uses at least 5)");
  cli.option("min-ssim", confidence.min_ssim, "SSIM threshold of the filter (-1: no photometric check)");
  cli.option("ssim-window", confidence.window, "SSIM window (odd)");
  cli.option("lr-max-diff", confidence.lr_max_diff_px, "left-right check tolerance of the filter (px)");
  cli.option("max-fill-gap", fill.max_gap_px, "longest row run of unknown pixels the hole fill closes (px)");
  cli.option("fill-median", fill.median_window, "median window over filled pixels (odd; <= 1: none)");
  bool lr_half_width = false;
  cli.flag("lr-half-width", lr_half_width,
           "left-right check against the matcher's own right view (its unsearched border band fails)");
  bool nonoccluded = false;
  cli.flag("nonoccluded", nonoccluded, "score mask0nocc == 255 only (Middlebury's nonocc set; default: != 0)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (const std::string why = confidence.problem(); !why.empty()) return cli.fail(why, 2);
  if (const std::string why = fill.problem(); !why.empty()) return cli.fail(why, 2);

  const fs::path dir(data);
  const cv::Mat left = cv::imread((dir / "im0.png").string(), cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread((dir / "im1.png").string(), cv::IMREAD_GRAYSCALE);
  cv::Mat mask = cv::imread((dir / "mask0nocc.png").string(), cv::IMREAD_GRAYSCALE);
  if (left.empty() || right.empty() || mask.empty())
    return cli.fail("cannot read im0.png, im1.png or mask0nocc.png in " + data, 1);
  if (left.size() != right.size() || left.size() != mask.size())
    return cli.fail("im0.png, im1.png and mask0nocc.png differ in size in " + data, 1);
  const pp::Result<cv::Mat> truth = ss::readPfm((dir / "disp0GT.pfm").string());
  if (!truth) return cli.fail(truth.error(), 1);
  if (truth->size() != left.size()) return cli.fail("disp0GT.pfm is not the size of im0.png", 1);
  const int ndisp = readNdisp(dir / "calib.txt");
  if (ndisp <= 0) return cli.fail("no ndisp= in " + (dir / "calib.txt").string(), 1);
  matcher.num_disparities = (ndisp + 15) / 16 * 16;
  if (nonoccluded) mask = mask == 255;
  confidence.lr_full_width = !lr_half_width;

  std::printf(
      "%s: %dx%d, ndisp %d -> num_disparities %d, block %d; filter: SSIM >= %.2f (window %d), "
      "left-right <= %.1f px (%s right view); fill: gap <= %d px, median %d\n",
      data.c_str(), left.cols, left.rows, ndisp, matcher.num_disparities, matcher.block_size, confidence.min_ssim,
      confidence.window, confidence.lr_max_diff_px, confidence.lr_full_width ? "full-width" : "matcher's",
      fill.max_gap_px, fill.median_window);
  std::printf("%-38s %8s %8s %8s %8s %8s %10s %10s %8s\n", "method", "bad1", "bad2", "EPE", "density", "time_s",
              "bad1_known", "bad2_known", "pixels");
  for (const std::string method : {"sgbm", "bm"}) {
    ss::DisparityOptions m = matcher;
    m.method = method;
    if (method == "bm") m.block_size = std::max(5, m.block_size);
    if (const std::string why = m.problem(); !why.empty()) return cli.fail(why, 2);
    const std::string name = method == "sgbm" ? "SGBM (hh4)" : "BM";
    for (const bool full_width : {false, true}) {
      auto start = std::chrono::steady_clock::now();
      const cv::Mat raw =
          full_width ? ss::computeFullWidthDisparity(left, right, m) : ss::computeDisparity(left, right, m);
      const double raw_s = secondsSince(start);
      start = std::chrono::steady_clock::now();
      const cv::Mat filtered = ss::filterDisparity(left, right, raw, confidence, m);
      const double filtered_s = raw_s + secondsSince(start);  // each row includes the ones it builds on
      start = std::chrono::steady_clock::now();
      const cv::Mat filled = ss::fillDisparityHoles(filtered, fill);
      const double filled_s = filtered_s + secondsSince(start);
      const std::string base = full_width ? name + " full-width" : name;
      for (const auto& [label, map, seconds] :
           {std::tuple{base, raw, raw_s}, std::tuple{base + " + filter", filtered, filtered_s},
            std::tuple{base + " + filter + fill", filled, filled_s}}) {
        const ss::DisparityScores s = ss::scoreDisparity(map, *truth, mask);
        std::printf("%-38s %7.2f%% %7.2f%% %8.3f %7.2f%% %8.3f %9.2f%% %9.2f%% %8d\n", label.c_str(), 100 * s.bad1,
                    100 * s.bad2, s.epe, 100 * s.density, seconds, 100 * s.bad1_known, 100 * s.bad2_known, s.evaluated);
      }
    }
  }
  return 0;
}
