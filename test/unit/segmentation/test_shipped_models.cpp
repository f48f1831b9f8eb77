// The models shipped in models/ still reach the scores recorded beside them (models/*.yaml, written
// by the training script) on small slices of the same data: synthetic sets rendered by the build
// with the generators and seeds of the recorded test sets, and the real AI4Mars held-out fold and
// MarsScapes panorama from ../shared/data when they are there.
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "planetary_perception/segmentation/evaluation.h"
#include "planetary_perception/segmentation/segmenter.h"

using namespace planetary_perception::segmentation;
namespace fs = std::filesystem;

namespace {

const std::string kModels = PP_MODELS_DIR;
const std::string kTestData = PP_TEST_DATA_DIR;
// The real data beside the repository, or where PP_SHARED_DATA says.
const std::string kShared = std::getenv("PP_SHARED_DATA") ? std::getenv("PP_SHARED_DATA") : PP_SHARED_DATA_DIR;

Confusion score(Segmenter& seg, const std::vector<LabelledImage>& items) {
  Confusion c(static_cast<int>(seg.classes().size()));
  for (const auto& item : items) {
    const auto pair = readLabelled(item, seg.classes());
    EXPECT_TRUE(pair.ok()) << pair.error();
    if (!pair) continue;
    const auto out = seg.run(pair->image);
    EXPECT_TRUE(out.ok()) << out.error();
    if (out) c.add(pair->truth, out->labels);
  }
  return c;
}

/// Every class of `recorded` (a map class -> IoU) reached within tolerance.
void expectScores(Segmenter& seg, const std::vector<LabelledImage>& items, const YAML::Node& recorded, double tolerance,
                  const std::string& what) {
  ASSERT_TRUE(recorded.IsMap()) << what << ": no recorded IoU";
  const Confusion c = score(seg, items);
  for (std::size_t k = 0; k < seg.classes().size(); ++k) {
    const std::string& name = seg.classes()[k];
    if (!recorded[name]) continue;
    const double iou = c.iou(static_cast<int>(k));
    if (std::isnan(iou)) continue;  // neither in the truth nor predicted (no tube on Mars yet)
    std::printf("%s: IoU %s %.4f (recorded %.4f)\n", what.c_str(), name.c_str(), iou, recorded[name].as<double>());
    EXPECT_GE(iou, recorded[name].as<double>() - tolerance) << what << ", class " << name;
  }
}

struct Shipped {
  Segmenter seg;
  YAML::Node meta;
};

Shipped load(const std::string& name) {
  auto seg = Segmenter::load(kModels + "/" + name + ".onnx");
  if (!seg) throw std::runtime_error(seg.error());
  return {std::move(seg).value(), YAML::LoadFile(kModels + "/" + name + ".yaml")};
}

std::vector<LabelledImage> folder(const std::string& path, int folds = 1, int fold = 0) {
  auto items = labelledFolder(path, folds, fold);
  if (!items) throw std::runtime_error(items.error());
  return *items;
}

}  // namespace

TEST(ShippedModels, RockSandTubeOnUnseenSyntheticDepots) {
  Shipped m = load("rock_sand_tube");
  // A slice (8 captures) of the recorded test set: same generator, seed and settings.
  expectScores(m.seg, folder(kTestData + "/depot_unseen"), m.meta["test"]["depot_unseen"]["iou"], 0.05,
               "unseen synthetic depots");
  // The edge refinement at the working width draws the tube and the rocks' outlines closer.
  ASSERT_GT(m.seg.edgeRefinement().radius, 0);
  ASSERT_TRUE(m.seg.edgeRefinement().at_working_width);
  const Confusion refined = score(m.seg, folder(kTestData + "/depot_unseen"));
  m.seg.setEdgeRefinement({});
  const Confusion coarse = score(m.seg, folder(kTestData + "/depot_unseen"));
  std::printf("unseen synthetic depots: IoU rock %.4f tube %.4f edge-refined, %.4f %.4f without\n", refined.iou(1),
              refined.iou(2), coarse.iou(1), coarse.iou(2));
  EXPECT_GT(refined.iou(1) + refined.iou(2), coarse.iou(1) + coarse.iou(2) + 0.01);
}

TEST(ShippedModels, RockSandOnTheRealAi4MarsHeldOutFold) {
  const std::string data = kShared + "/ai4mars_msl_train150";
  if (!fs::exists(data + "/index.csv")) GTEST_SKIP() << data << " is absent: the real-image check is skipped";
  Shipped m = load("rock_sand_tube");
  expectScores(m.seg, folder(data, m.meta["folds"].as<int>(), m.meta["fold"].as<int>()),
               m.meta["validation"]["ai4mars"]["iou"], 0.01, "AI4Mars held-out fold");
}

TEST(ShippedModels, SkyTerrainOnUnseenSyntheticHorizons) {
  Shipped m = load("sky_terrain");
  expectScores(m.seg, folder(kTestData + "/horizons_unseen"), m.meta["test"]["horizons_unseen"]["iou"], 0.02,
               "unseen synthetic horizons");
  // The edge refinement lifts the network's sky (0.970 to 0.989 on the 60 views of the recorded set).
  ASSERT_GT(m.seg.edgeRefinement().radius, 0);
  const Confusion refined = score(m.seg, folder(kTestData + "/horizons_unseen"));
  m.seg.setEdgeRefinement({});
  const Confusion coarse = score(m.seg, folder(kTestData + "/horizons_unseen"));
  std::printf("unseen synthetic horizons: IoU sky %.4f edge-refined, %.4f without\n", refined.iou(1), coarse.iou(1));
  EXPECT_GT(refined.iou(1), coarse.iou(1) + 0.005);
}

TEST(ShippedModels, SkyTerrainOnTheRealMarsScapesPanorama) {
  const std::string data = kShared + "/marsscapes_137_1";
  if (!fs::exists(data)) GTEST_SKIP() << data << " is absent: the real-image check is skipped";
  Shipped m = load("sky_terrain");
  expectScores(m.seg, folder(data), m.meta["test"]["marsscapes_137_1"]["iou"], 0.01, "MarsScapes 137_1");
  // Keeping only the sky that reaches the top row drops ground taken for sky, never real sky (the
  // network's; the edge refinement removes much of that ground itself).
  ASSERT_EQ(m.seg.topConnected(), (std::vector<std::string>{"sky"}));
  m.seg.setEdgeRefinement({});
  const Confusion kept = score(m.seg, folder(data));
  m.seg.setTopConnected(false);
  const Confusion raw = score(m.seg, folder(data));
  std::printf("MarsScapes 137_1: IoU sky %.4f top-connected, %.4f the network alone\n", kept.iou(1), raw.iou(1));
  EXPECT_GT(kept.iou(1), raw.iou(1));
}
