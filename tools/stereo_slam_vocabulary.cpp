// stereo_slam_vocabulary: trains the place-recognition vocabulary of stereo SLAM
// (stereo_slam/place_recognition.h) on the left images of datasets in the EuRoC ASL layout.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/stereo_slam/features.h"
#include "planetary_perception/stereo_slam/place_recognition.h"

namespace fs = std::filesystem;
namespace pp = planetary_perception;
namespace ss = planetary_perception::stereo_slam;

namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The left images of a dataset: DIR/mav0/cam0/data/*.png, or DIR/*.png for a plain folder; by name
// (EuRoC names are nanosecond stamps of equal length, so this is time order).
std::vector<fs::path> leftImages(const fs::path& dir) {
  fs::path folder = dir / "mav0" / "cam0" / "data";
  if (!fs::is_directory(folder)) folder = dir;
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec))
    if (entry.is_regular_file() && entry.path().extension() == ".png") out.push_back(entry.path());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> data;
  std::string out;
  ss::FeatureOptions features;
  int every = 1, branching = 10, levels = 4, seed = 1;
  bool force = false;
  pp::CommandLine cli("stereo_slam_vocabulary",
                      "Trains a bag-of-binary-words vocabulary for stereo SLAM's place recognition from the left\n"
                      "images (mav0/cam0/data/*.png) of one or more datasets in the EuRoC ASL layout.");
  cli.option("data", data, "dataset folders, comma-separated (EuRoC ASL layout, or folders of .png)");
  cli.option("out", out, "vocabulary file to write (.yml.gz: compressed)", true);
  cli.option("features", features.type, "descriptor: akaze or orb (must match the SLAM's)");
  cli.option("every", every, "use every Nth image of each dataset");
  cli.option("max-features", features.max_features, "features per image (0: all)");
  cli.option("akaze-threshold", features.akaze_threshold, "AKAZE detector threshold");
  cli.option("branching", branching, "children per node of the vocabulary tree");
  cli.option("levels", levels, "depth of the tree (branching^levels words at most)");
  cli.option("seed", seed, "seed of the k-means++ seeding");
  cli.flag("force", force, "overwrite an existing file");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (data.empty()) return cli.fail("give at least one dataset with --data", 2);
  if (every < 1) return cli.fail("--every must be at least 1", 2);
  if (const std::string why = features.problem(); !why.empty()) return cli.fail(why, 2);
  if (fs::exists(out) && !force) return cli.fail(out + " exists (use --force to overwrite)", 2);

  const ss::FeatureExtractor extractor(features);
  const auto start = std::chrono::steady_clock::now();
  std::vector<cv::Mat> descriptors;
  long total = 0;
  for (const std::string& dir : data) {
    const std::vector<fs::path> images = leftImages(dir);
    if (images.empty()) return cli.fail("no .png images in " + dir + " (nor in its mav0/cam0/data)", 1);
    int used = 0;
    for (std::size_t i = 0; i < images.size(); i += static_cast<std::size_t>(every)) {
      const cv::Mat grey = cv::imread(images[i].string(), cv::IMREAD_GRAYSCALE);
      if (grey.empty()) return cli.fail("cannot read the image " + images[i].string(), 1);
      ss::ImageFeatures f = extractor.extract(grey);
      if (f.descriptors.empty()) continue;
      total += f.descriptors.rows;
      descriptors.push_back(f.descriptors);
      ++used;
    }
    std::printf("%s: %d of %zu images\n", dir.c_str(), used, images.size());
  }
  const double feature_s = secondsSince(start);
  std::printf("%ld %s descriptors from %zu images in %.1f s\n", total, features.type.c_str(), descriptors.size(),
              feature_s);

  const auto train_start = std::chrono::steady_clock::now();
  const auto vocabulary =
      ss::Vocabulary::train(descriptors, branching, levels, static_cast<std::uint64_t>(std::max(seed, 0)));
  if (!vocabulary) return cli.fail(vocabulary.error(), 1);
  const double train_s = secondsSince(train_start);
  if (const pp::Status s = vocabulary->save(out); !s) return cli.fail(s.error(), 1);
  std::printf("%s: %d words (branching %d, %d levels, %d-byte descriptors), trained in %.1f s, %.2f MB\n", out.c_str(),
              vocabulary->words(), branching, levels, vocabulary->descriptorBytes(), train_s,
              static_cast<double>(fs::file_size(out)) / 1e6);
  return 0;
}
