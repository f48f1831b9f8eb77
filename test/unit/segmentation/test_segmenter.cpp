// The segmentation library on models the training script made for the test (two optimiser
// steps on the test depot, and on test horizons): OpenCV's dnn gives the network's own output, any image size works,
// masks and blob removal do what they say, bad models are refused naming the file.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/segmentation/segmenter.h"

using planetary_perception::segmentation::Segmenter;
namespace fs = std::filesystem;

namespace {

const std::string kModel = std::string(PP_TEST_MODEL_DIR) + "/tiny.onnx";
const std::string kCheck = std::string(PP_TEST_MODEL_DIR) + "/check";

// OpenCV's dnn gives, within float rounding, the probabilities the script wrote beside its model.
void expectTheScriptsOutput(const std::string& model, const std::string& check, cv::Size stride) {
  auto seg = Segmenter::load(model);
  ASSERT_TRUE(seg.ok()) << seg.error();
  EXPECT_EQ(seg->classes(), (std::vector<std::string>{"sand", "rock", "tube"}));
  EXPECT_EQ(seg->stride(), stride);
  // The script writes the rock network's edge refinement into its YAML; its check is the network's.
  EXPECT_GT(seg->edgeRefinement().radius, 0);
  EXPECT_TRUE(seg->edgeRefinement().at_working_width);
  seg.value().setEdgeRefinement({});
  const cv::Mat input = cv::imread(check + "/input.png", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(input.empty());
  std::ifstream shape_file(check + "/output.txt");
  int n, c, h, w;
  shape_file >> n >> c >> h >> w;
  ASSERT_EQ(c, 3);
  std::vector<float> expected(static_cast<std::size_t>(c) * h * w);
  std::ifstream(check + "/output.f32", std::ios::binary)
      .read(reinterpret_cast<char*>(expected.data()), static_cast<std::streamsize>(expected.size() * sizeof(float)));
  auto out = seg.value().run(input);
  ASSERT_TRUE(out.ok()) << out.error();
  ASSERT_EQ(out->probabilities.size(), 3u);
  ASSERT_EQ(out->labels.size(), input.size());
  double worst = 0;
  for (int k = 0; k < c; ++k)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        worst = std::max(worst, std::abs(static_cast<double>(out->probabilities[k].at<float>(y, x)) -
                                         expected[(static_cast<std::size_t>(k) * h + y) * w + x]));
  EXPECT_LT(worst, 1e-4);
}

}  // namespace

TEST(Segmenter, ReproducesTheTrainingScriptsOutput) { expectTheScriptsOutput(kModel, kCheck, cv::Size(24, 16)); }

// The shipped rock model's architecture (a U-Net, stride 32), trained by the same script.
TEST(Segmenter, ReproducesTheTrainingScriptsUNet) {
  const std::string dir(PP_TEST_MODEL_DIR);
  expectTheScriptsOutput(dir + "/tiny_unet.onnx", dir + "/check_unet", cv::Size(32, 32));
}

TEST(Segmenter, AnySizeAndColourGivesNormalisedProbabilities) {
  auto seg = Segmenter::load(kModel);
  ASSERT_TRUE(seg.ok()) << seg.error();
  cv::Mat colour(131, 203, CV_8UC3);
  cv::randu(colour, 0, 255);
  auto out = seg.value().run(colour);
  ASSERT_TRUE(out.ok()) << out.error();
  EXPECT_EQ(out->labels.size(), colour.size());
  cv::Mat sum = out->probabilities[0] + out->probabilities[1] + out->probabilities[2];
  double lo, hi;
  cv::minMaxLoc(sum, &lo, &hi);
  EXPECT_NEAR(lo, 1.0, 1e-4);
  EXPECT_NEAR(hi, 1.0, 1e-4);
  double max_label;
  cv::minMaxLoc(out->labels, nullptr, &max_label);
  EXPECT_LE(max_label, 2.0);
  EXPECT_FALSE(seg.value().run(cv::Mat()).ok());
  EXPECT_FALSE(seg.value().run(cv::Mat(10, 10, CV_16UC1)).ok());
}

TEST(Segmenter, ResizesToItsWorkingWidthAndBack) {
  auto seg = Segmenter::load(kModel);
  ASSERT_TRUE(seg.ok()) << seg.error();
  const cv::Mat input = cv::imread(kCheck + "/input.png", cv::IMREAD_GRAYSCALE);
  ASSERT_EQ(input.cols, seg->inputWidth()) << "the check image is at the model's working width";
  auto native = seg.value().run(input);
  ASSERT_TRUE(native.ok()) << native.error();
  // Twice as large (a full-resolution camera): inference at the working width, probabilities
  // brought back to the large image, close to the native ones upsampled.
  cv::Mat big;
  cv::resize(input, big, input.size() * 2, 0, 0, cv::INTER_LINEAR);
  auto out = seg.value().run(big);
  ASSERT_TRUE(out.ok()) << out.error();
  ASSERT_EQ(out->labels.size(), big.size());
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(out->probabilities[k].size(), big.size());
    cv::Mat expected;
    cv::resize(native->probabilities[k], expected, big.size(), 0, 0, cv::INTER_LINEAR);
    EXPECT_LT(cv::mean(cv::abs(out->probabilities[k] - expected))[0], 0.02) << "class " << k;
  }
}

TEST(Segmenter, RunsTheSkyTerrainNetworkTheScriptTrains) {
  auto seg = Segmenter::load(std::string(PP_TEST_MODEL_DIR) + "/tiny_sky.onnx");
  ASSERT_TRUE(seg.ok()) << seg.error();
  EXPECT_EQ(seg->classes(), (std::vector<std::string>{"terrain", "sky"}));
  EXPECT_EQ(seg->stride(), cv::Size(32, 32));
  EXPECT_EQ(seg->inputWidth(), 160);
  cv::Mat image(366, 484, CV_8UC1);
  cv::randu(image, 0, 255);
  auto out = seg.value().run(image);
  ASSERT_TRUE(out.ok()) << out.error();
  ASSERT_EQ(out->probabilities.size(), 2u);
  EXPECT_EQ(out->probabilities[1].size(), image.size());
  double lo, hi;
  cv::minMaxLoc(out->probabilities[0] + out->probabilities[1], &lo, &hi);
  EXPECT_NEAR(lo, 1.0, 1e-4);
  EXPECT_NEAR(hi, 1.0, 1e-4);
  // The script's YAML names sky top_connected: every sky region reaches the top row.
  EXPECT_EQ(seg->topConnected(), (std::vector<std::string>{"sky"}));
  cv::Mat ids, stats, centroids;
  const int n = cv::connectedComponentsWithStats(out->labels == 1, ids, stats, centroids, 8);
  for (int i = 1; i < n; ++i) EXPECT_EQ(stats.at<int>(i, cv::CC_STAT_TOP), 0) << "sky region " << i;
}

TEST(Segmenter, KeepsATopConnectedClassOnlyWhereItReachesTheTopRow) {
  // Three classes; class 1 (sky) is a band from the top row and a floating patch below it.
  Segmenter::Output out;
  cv::Mat p0(30, 40, CV_32F, cv::Scalar(0.2)), p1(30, 40, CV_32F, cv::Scalar(0.1)), p2(30, 40, CV_32F, cv::Scalar(0.7));
  for (const cv::Rect& r : {cv::Rect(0, 0, 40, 8), cv::Rect(10, 15, 6, 6)}) {
    p1(r).setTo(0.6), p0(r).setTo(0.1), p2(r).setTo(0.3);
  }
  p0(cv::Rect(10, 15, 3, 6)).setTo(0.35), p2(cv::Rect(10, 15, 3, 6)).setTo(0.05);  // there class 0 comes next
  out.probabilities = {p0, p1, p2};
  out.labels = cv::Mat(30, 40, CV_8UC1, cv::Scalar(2));
  out.labels(cv::Rect(0, 0, 40, 8)).setTo(1), out.labels(cv::Rect(10, 15, 6, 6)).setTo(1);
  Segmenter::keepTopConnected(out, 1);
  EXPECT_EQ(cv::countNonZero(out.labels == 1), 40 * 8);  // the band stays
  EXPECT_EQ(out.labels.at<std::uint8_t>(17, 11), 0);     // the patch: its next best class
  EXPECT_EQ(out.labels.at<std::uint8_t>(17, 14), 2);
  EXPECT_FLOAT_EQ(out.probabilities[1].at<float>(17, 14), 0.0f);
  EXPECT_NEAR(out.probabilities[0].at<float>(17, 14) + out.probabilities[2].at<float>(17, 14), 1.0, 1e-6);
  EXPECT_NEAR(out.probabilities[2].at<float>(17, 14), 0.75, 1e-6);  // 0.3 / (1 - 0.6)
  EXPECT_FLOAT_EQ(out.probabilities[1].at<float>(3, 3), 0.6f);
}

TEST(Segmenter, EdgeRefinementMovesACoarseBoundaryOntoTheImagesEdge) {
  // A bright sky above row 40 over textured ground; the network's sky ends 4 rows too low (8 on the
  // left, a step of its stride), and it took a block of the smooth sky for ground.
  cv::Mat guide(96, 128, CV_32F);
  cv::randu(guide, 0.1, 0.4);
  guide.rowRange(0, 40).setTo(0.9);
  cv::Mat sky = cv::Mat::zeros(guide.size(), CV_32F);
  sky.rowRange(0, 44).setTo(0.9);
  sky(cv::Rect(0, 44, 64, 4)).setTo(0.9);
  sky(cv::Rect(80, 8, 16, 12)).setTo(0.2);  // the block
  std::vector<cv::Mat> p{1 - sky, sky.clone()};
  Segmenter::refineEdges(p, guide, 12, 1e-3);
  const cv::Mat labels = p[1] > p[0];
  const cv::Mat truth = cv::Mat::zeros(guide.size(), CV_8U);
  truth.rowRange(0, 40).setTo(255);
  const int before = cv::countNonZero((sky > 0.5) != truth), after = cv::countNonZero(labels != truth);
  std::printf("wrong pixels: %d before, %d after the refinement\n", before, after);
  EXPECT_LT(after, before / 3);
  EXPECT_GT(p[1].at<float>(14, 88), 0.5f) << "the block in the smooth sky stays ground";
  EXPECT_LT(p[1].at<float>(46, 20), 0.5f) << "sky stays on the ground";
  cv::Mat sum = p[0] + p[1];
  double lo, hi;
  cv::minMaxLoc(sum, &lo, &hi);
  EXPECT_NEAR(lo, 1.0, 1e-5);
  EXPECT_NEAR(hi, 1.0, 1e-5);
  cv::minMaxLoc(p[1], &lo, &hi);
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0 + 1e-5);
}

TEST(Segmenter, EdgeRefinementAtTheWorkingWidthFiltersBeforeTheResize) {
  // The tiny model works at 244 px; an image twice as wide, refined from the YAML at the working
  // width, is the network's probabilities there, filtered by the resized image, then resized.
  const std::string dir = ::testing::TempDir() + "/pp_working_refinement";
  fs::create_directories(dir);
  fs::copy_file(kModel, dir + "/m.onnx", fs::copy_options::overwrite_existing);
  std::ofstream(dir + "/m.yaml") << "classes: [sand, rock, tube]\nstride: [16, 24]\ninput_width: 244\n"
                                    "edge_refinement: {radius: 3, eps: 1e-3, at_working_width: true}\n";
  auto refined = Segmenter::load(dir + "/m.onnx");
  ASSERT_TRUE(refined.ok()) << refined.error();
  EXPECT_TRUE(refined->edgeRefinement().at_working_width);
  auto plain = Segmenter::load(kModel);
  ASSERT_TRUE(plain.ok()) << plain.error();
  plain.value().setEdgeRefinement({});
  cv::Mat image = cv::imread(kCheck + "/input.png", cv::IMREAD_GRAYSCALE);
  ASSERT_EQ(image.cols, 244);
  cv::Mat large;
  cv::resize(image, large, image.size() * 2, 0, 0, cv::INTER_NEAREST);  // INTER_AREA gives `image` back
  auto out = refined.value().run(large);
  auto working = plain.value().run(image);
  ASSERT_TRUE(out.ok() && working.ok());
  cv::Mat guide;
  image.convertTo(guide, CV_32F, 1.0 / 255);
  std::vector<cv::Mat> p = working->probabilities;
  Segmenter::refineEdges(p, guide, 3, 1e-3);
  double worst = 0;
  for (std::size_t c = 0; c < 3; ++c) {
    cv::Mat expected;
    cv::resize(p[c], expected, large.size(), 0, 0, cv::INTER_LINEAR);
    worst = std::max(worst, cv::norm(out->probabilities[c], expected, cv::NORM_INF));
  }
  EXPECT_LT(worst, 1e-5);
  // Not the full-resolution refinement (the radius doubled on the large image).
  refined.value().setEdgeRefinement({3, 1e-3, false});
  auto full = refined.value().run(large);
  ASSERT_TRUE(full.ok());
  EXPECT_GT(cv::norm(full->probabilities[1], out->probabilities[1], cv::NORM_INF), 1e-3);
}

TEST(Segmenter, MasksThresholdAndDropSmallBlobs) {
  Segmenter::Output out;
  cv::Mat rock = cv::Mat::zeros(40, 40, CV_32F);
  rock(cv::Rect(2, 2, 10, 10)).setTo(0.9);   // 100 px blob
  rock(cv::Rect(30, 30, 2, 2)).setTo(0.95);  // 4 px blob
  rock(cv::Rect(20, 2, 5, 5)).setTo(0.4);    // under the threshold
  out.probabilities = {1 - rock, rock};
  EXPECT_EQ(cv::countNonZero(Segmenter::mask(out, 1, 0.5)), 104);
  EXPECT_EQ(cv::countNonZero(Segmenter::mask(out, 1, 0.5, 10)), 100);
  EXPECT_EQ(cv::countNonZero(Segmenter::mask(out, 1, 0.3, 10)), 125);
}

TEST(Segmenter, RefusesBadModelsNamingTheFile) {
  EXPECT_NE(Segmenter::load("/nonexistent/model.onnx").error().find("/nonexistent/model.onnx"), std::string::npos);
  const std::string dir = ::testing::TempDir() + "/pp_bad_models";
  fs::create_directories(dir);
  // A model whose YAML names two classes for a three-class network.
  fs::copy_file(kModel, dir + "/two.onnx", fs::copy_options::overwrite_existing);
  std::ofstream(dir + "/two.yaml") << "classes: [terrain, sky]\nstride: [16, 24]\n";
  const auto two = Segmenter::load(dir + "/two.onnx");
  ASSERT_FALSE(two.ok());
  EXPECT_NE(two.error().find("3 outputs per pixel"), std::string::npos) << two.error();
  EXPECT_NE(two.error().find("2 classes"), std::string::npos) << two.error();
  // top_connected naming a class the model does not have.
  fs::copy_file(kModel, dir + "/top.onnx", fs::copy_options::overwrite_existing);
  std::ofstream(dir + "/top.yaml") << "classes: [sand, rock, tube]\nstride: [16, 24]\ntop_connected: [sky]\n";
  const auto top = Segmenter::load(dir + "/top.onnx");
  ASSERT_FALSE(top.ok());
  EXPECT_NE(top.error().find("top_connected names 'sky'"), std::string::npos) << top.error();
  // An edge refinement without a usable radius.
  fs::copy_file(kModel, dir + "/edge.onnx", fs::copy_options::overwrite_existing);
  std::ofstream(dir + "/edge.yaml") << "classes: [sand, rock, tube]\nstride: [16, 24]\nedge_refinement: {radius: -2}\n";
  const auto edge = Segmenter::load(dir + "/edge.onnx");
  ASSERT_FALSE(edge.ok());
  EXPECT_NE(edge.error().find("edge_refinement"), std::string::npos) << edge.error();
  // Not ONNX at all.
  std::ofstream(dir + "/junk.onnx") << "not a network";
  std::ofstream(dir + "/junk.yaml") << "classes: [a, b]\nstride: [8, 8]\n";
  const auto junk = Segmenter::load(dir + "/junk.onnx");
  ASSERT_FALSE(junk.ok());
  EXPECT_NE(junk.error().find("junk.onnx"), std::string::npos);
  // No YAML beside the ONNX.
  fs::copy_file(kModel, dir + "/bare.onnx", fs::copy_options::overwrite_existing);
  EXPECT_NE(Segmenter::load(dir + "/bare.onnx").error().find("bare.yaml"), std::string::npos);
  fs::remove_all(dir);
}
