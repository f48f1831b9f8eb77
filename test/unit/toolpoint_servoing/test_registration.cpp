#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <Eigen/Core>

#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/toolpoint_servoing/msac.h"
#include "planetary_perception/toolpoint_servoing/registration.h"
#include "planetary_perception/toolpoint_servoing/seqslam.h"
#include "planetary_perception/world/closeup.h"
#include "texture.h"

namespace tp = planetary_perception::toolpoint;
namespace world = planetary_perception::world;

namespace {

using planetary_perception::toolpoint::test::texture;

cv::Mat warp(const cv::Mat& image, const tp::Similarity& s, cv::Size size) {
  cv::Mat M, out;
  cv::eigen2cv(Eigen::Matrix<double, 2, 3>(s.matrix()), M);
  cv::warpAffine(image, out, M, size, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return out;
}

tp::RegistrationOptions options(const std::string& method) {
  tp::RegistrationOptions o;
  o.method = method;
  return o;
}

// A real pair registered within 10 px from a prior 4 degrees and 4 % off, as the toolpoint case
// would know it.
void expectRegisters(const tp::Registrar& registrar, const cv::Mat& query, const cv::Mat& reference,
                     const Eigen::Matrix<double, 2, 3>& truth, const std::string& what) {
  const tp::Similarity t = tp::Similarity::fromAffine(truth);
  tp::RegistrationPrior prior;
  prior.query_to_reference = {t.scale * 1.04, t.rotation_rad - 4 * M_PI / 180, t.tx, t.ty};
  const tp::Registration reg = registrar.registerImages(query, reference, prior);
  ASSERT_TRUE(reg.ok()) << what << ": " << reg.message;
  EXPECT_LT(tp::cornerError(reg.query_to_reference.matrix(), truth, query.cols, query.rows), 10.0) << what;
}

}  // namespace

TEST(Similarity, ComposeInverseAndAffineRoundTrip) {
  const tp::Similarity a{1.3, 0.4, 12, -7}, b{0.8, -1.1, -3, 25};
  const cv::Point2d p(31, -17);
  const cv::Point2d ab = a.compose(b).apply(p), direct = a.apply(b.apply(p));
  EXPECT_NEAR(ab.x, direct.x, 1e-9);
  EXPECT_NEAR(ab.y, direct.y, 1e-9);
  const cv::Point2d back = a.inverse().apply(a.apply(p));
  EXPECT_NEAR(back.x, p.x, 1e-9);
  EXPECT_NEAR(back.y, p.y, 1e-9);
  const tp::Similarity c = tp::Similarity::fromAffine(a.matrix());
  EXPECT_NEAR(c.scale, a.scale, 1e-12);
  EXPECT_NEAR(c.rotation_rad, a.rotation_rad, 1e-12);
  EXPECT_NEAR(tp::cornerError(a.matrix(), c.matrix(), 100, 80), 0.0, 1e-9);
}

TEST(Similarity, AboutAPointKeepsItsImage) {
  const tp::Similarity a{1.3, 0.4, 12, -7};
  const cv::Point2d p(31, -17);
  const tp::Similarity b = a.about(p, 0.9, -0.2);
  EXPECT_EQ(b.scale, 0.9);
  EXPECT_EQ(b.rotation_rad, -0.2);
  EXPECT_NEAR(b.apply(p).x, a.apply(p).x, 1e-9);
  EXPECT_NEAR(b.apply(p).y, a.apply(p).y, 1e-9);
  EXPECT_GT(cv::norm(b.apply({0, 0}) - a.apply({0, 0})), 1.0);  // elsewhere it moves
}

TEST(Msac, RecoversSimilarityAmongOutliers) {
  const tp::Similarity truth{1.1, 0.2, 14, -9};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 400), noise(-0.5, 0.5);
  std::vector<tp::Correspondence> c;
  for (int i = 0; i < 100; ++i) {
    const cv::Point2d q(u(rng), u(rng));
    const cv::Point2d r = i % 10 < 6 ? cv::Point2d(u(rng), u(rng))  // 60 % outliers
                                     : truth.apply(q) + cv::Point2d(noise(rng), noise(rng));
    c.push_back({cv::Point2f(q), cv::Point2f(r), 0});
  }
  const auto result = tp::estimateSimilarityMsac(c, tp::MsacOptions{});
  ASSERT_TRUE(result) << result.error();
  EXPECT_EQ(result->inliers.size(), 40u);
  EXPECT_LT(tp::cornerError(result->model.matrix(), truth.matrix(), 400, 400), 1.0);
  EXPECT_FALSE(tp::estimateSimilarityMsac({c[0]}, tp::MsacOptions{}));
}

TEST(PatchNormalise, ZeroMeanUnitDeviationAndFloor) {
  cv::Mat image;
  texture(120, 100, 1).convertTo(image, CV_32F, 1.0 / 255);
  const cv::Mat n = tp::patchNormalise(image, 11, 0.1);
  cv::Scalar mean, sd;
  cv::meanStdDev(n(cv::Rect(20, 20, 80, 60)), mean, sd);
  EXPECT_NEAR(mean[0], 0.0, 0.2);
  // A flat image: the floor keeps the result finite and zero.
  const cv::Mat flat = tp::patchNormalise(cv::Mat(50, 50, CV_32F, cv::Scalar(0.5)), 11, 0.1);
  EXPECT_LT(cv::norm(flat, cv::NORM_INF), 1e-5);
}

class RegistrationMethods : public ::testing::TestWithParam<std::string> {};

TEST_P(RegistrationMethods, IdentityIsRecovered) {
  const cv::Mat image = texture(480, 360, 2);
  const auto r = tp::makeRegistrar(options(GetParam()));
  ASSERT_TRUE(r);
  const tp::Registration reg = r->registerImages(image, image);
  ASSERT_TRUE(reg.ok()) << reg.message;
  EXPECT_LT(tp::cornerError(reg.query_to_reference.matrix(), tp::Similarity{}.matrix(), 480, 360), 1.0);
}

TEST_P(RegistrationMethods, KnownSimilarityIsRecovered) {
  const cv::Mat reference = texture(600, 450, 3);
  // query -> reference: 6 degrees, 5 % larger, shifted; the query is the reference seen through the inverse.
  const tp::Similarity truth{1.05, 6 * M_PI / 180, 40, -25};
  const cv::Mat query = warp(reference, truth.inverse(), cv::Size(480, 360));
  const auto r = tp::makeRegistrar(options(GetParam()));
  // Roughly known, as in the toolpoint case: 2 degrees and 2 % off.
  tp::RegistrationPrior prior;
  prior.query_to_reference = {1.03, 4 * M_PI / 180, 0, 0};
  const tp::Registration reg = r->registerImages(query, reference, prior);
  ASSERT_TRUE(reg.ok()) << reg.message;
  EXPECT_LT(tp::cornerError(reg.query_to_reference.matrix(), truth.matrix(), 480, 360), 2.0);
  EXPECT_GT(reg.inliers, 6);
}

INSTANTIATE_TEST_SUITE_P(All, RegistrationMethods, ::testing::Values("seqslam", "sift", "orb", "akaze"));

TEST(SeqSlam, SsdAndSadAgreeOnAShift) {
  const cv::Mat reference = texture(200, 160, 4);
  const tp::Similarity truth{1, 0, 9, -6};
  const cv::Mat query = warp(reference, truth.inverse(), cv::Size(200, 160));
  cv::Mat q, r;
  query.convertTo(q, CV_32F, 1.0 / 255);
  reference.convertTo(r, CV_32F, 1.0 / 255);
  tp::SeqSlamOptions o;
  o.trajectory_length = 40;
  o.trajectory_points = 3;
  o.patch_size = 21;
  const cv::Mat qn = tp::patchNormalise(q, 11, 0.1), rn = tp::patchNormalise(r, 11, 0.1);
  const auto fast = tp::seqslamCorrespondences(qn, rn, o);
  o.difference = "sad";
  const auto slow = tp::seqslamCorrespondences(qn, rn, o);
  ASSERT_EQ(fast.size(), slow.size());
  ASSERT_GT(fast.size(), 4u);
  int agree = 0;
  for (size_t i = 0; i < fast.size(); ++i) {
    const cv::Point2d want = truth.apply(cv::Point2d(fast[i].query));
    EXPECT_LT(cv::norm(cv::Point2d(fast[i].reference) - want), 1.0) << i;
    agree += cv::norm(fast[i].reference - slow[i].reference) < 1.0;
  }
  EXPECT_EQ(agree, static_cast<int>(fast.size()));
}

TEST(SeqSlam, MindDescribesStructureNotBrightness) {
  cv::Mat image;
  texture(200, 150, 5).convertTo(image, CV_32F, 1.0 / 255);
  const cv::Mat m = tp::mindDescriptor(image);
  ASSERT_EQ(m.type(), CV_32FC(8));
  ASSERT_EQ(m.size(), image.size());
  double lo, hi;
  cv::minMaxLoc(m.reshape(1), &lo, &hi);
  EXPECT_GT(lo, 0.0);
  EXPECT_NEAR(hi, 1.0, 1e-6);
  // Contrast and brightness (even reversed) leave it as it is.
  const cv::Mat other = tp::mindDescriptor(0.9f - 0.3f * image);
  EXPECT_LT(cv::norm(m, other, cv::NORM_INF), 1e-3);
}

TEST(Registration, MindRegistersAFoldedModality) {
  // A modality that maps intensity non-monotonically (dark and bright both become bright), as
  // materials do between visible and thermal images: intensity SeqSLAM, even contrast-invariant,
  // loses the pair; MIND keeps it.
  const cv::Mat reference = texture(600, 450, 4);
  const tp::Similarity truth{1.05, 3 * M_PI / 180, 40, -25};
  cv::Mat query = warp(reference, truth.inverse(), cv::Size(480, 360));
  query.convertTo(query, CV_32F);
  query = cv::abs(2 * query - 255);
  query.convertTo(query, CV_8U);
  tp::RegistrationPrior prior;
  prior.query_to_reference = {1.03, 2 * M_PI / 180, 0, 0};
  const auto error = [&](const tp::Registration& r) {
    return r.ok() ? tp::cornerError(r.query_to_reference.matrix(), truth.matrix(), 480, 360) : 1e9;
  };
  auto o = options("seqslam");
  o.seqslam.contrast_invariant = true;
  EXPECT_GT(error(tp::makeRegistrar(o)->registerImages(query, reference, prior)), 10.0);
  o.seqslam.contrast_invariant = false;
  o.seqslam.representation = "mind";
  const tp::Registration reg = tp::makeRegistrar(o)->registerImages(query, reference, prior);
  ASSERT_TRUE(reg.ok()) << reg.message;
  EXPECT_LT(error(reg), 3.0);
}

TEST(Registration, BadInputAndOptions) {
  const auto r = tp::makeRegistrar(options("seqslam"));
  const cv::Mat image = texture(100, 100, 5);
  EXPECT_EQ(r->registerImages(cv::Mat(), image).status, tp::RegistrationStatus::kBadInput);
  EXPECT_EQ(r->registerImages(cv::Mat(20, 20, CV_8U), image).status, tp::RegistrationStatus::kBadInput);
  EXPECT_EQ(r->registerImages(cv::Mat(100, 100, CV_32F), image).status, tp::RegistrationStatus::kBadInput);
  std::string why;
  auto o = options("surf");
  EXPECT_FALSE(tp::makeRegistrar(o, &why));
  EXPECT_NE(why.find("method"), std::string::npos);
  o = options("seqslam");
  o.seqslam.trajectory_length = 99;
  EXPECT_FALSE(tp::makeRegistrar(o, &why));
  EXPECT_NE(why.find("trajectory_length"), std::string::npos);
}

TEST(Registration, CriteriaRejectAWrongRotation) {
  const cv::Mat reference = texture(600, 450, 6);
  const tp::Similarity truth{1.0, 25 * M_PI / 180, 30, 10};
  const cv::Mat query = warp(reference, truth.inverse(), cv::Size(480, 360));
  // A feature method finds the 25 degrees, which the zero-rotation prior does not allow.
  const tp::Registration reg = tp::makeRegistrar(options("sift"))->registerImages(query, reference);
  EXPECT_EQ(reg.status, tp::RegistrationStatus::kCriteriaFailed) << reg.message;
  tp::RegistrationPrior prior;
  prior.query_to_reference = truth;
  EXPECT_TRUE(tp::makeRegistrar(options("sift"))->registerImages(query, reference, prior).ok());
}

// A distance estimate far off: the prior's scale 25 % too small, beyond the criteria's 15 % and
// what SeqSLAM's patches tolerate. Scale hypotheses judged against themselves find it, tried only
// after the prior's scale failed; a good prior stops at the prior's scale.
TEST(Registration, ScaleHypothesesOnFailure) {
  const cv::Mat reference = texture(900, 700, 8);
  const tp::Similarity truth{0.8, 3 * M_PI / 180, 150, 120};
  const cv::Mat query = warp(reference, truth.inverse(), cv::Size(480, 360));
  const cv::Point2d centre(0.5 * (query.cols - 1), 0.5 * (query.rows - 1));
  auto priorWithScale = [&](double factor) {
    tp::RegistrationPrior prior;
    prior.query_to_reference = {truth.scale * factor, truth.rotation_rad, 0, 0};
    const cv::Point2d c = prior.query_to_reference.apply(centre), t = truth.apply(centre);
    prior.query_to_reference.tx = t.x - c.x;
    prior.query_to_reference.ty = t.y - c.y;
    prior.translation_known = true;
    return prior;
  };
  auto o = options("seqslam");
  o.reference_crop_factor = 2;
  EXPECT_FALSE(tp::makeRegistrar(o)->registerImages(query, reference, priorWithScale(0.75)).ok());
  o.scale_steps = 2;
  o.scale_search_on_failure = true;
  o.criteria.scale_about_hypothesis = true;
  const auto registrar = tp::makeRegistrar(o);
  const tp::Registration reg = registrar->registerImages(query, reference, priorWithScale(0.75));
  ASSERT_TRUE(reg.ok()) << reg.message;
  EXPECT_LT(tp::cornerError(reg.query_to_reference.matrix(), truth.matrix(), query.cols, query.rows), 10.0);
  const tp::Registration good = registrar->registerImages(query, reference, priorWithScale(1.02));
  ASSERT_TRUE(good.ok()) << good.message;
  EXPECT_LT(tp::cornerError(good.query_to_reference.matrix(), truth.matrix(), query.cols, query.rows), 10.0);
  EXPECT_LT(good.seconds, reg.seconds);  // the prior's scale was accepted: no other hypothesis tried
}

TEST(Registration, CropAboutThePrediction) {
  const cv::Size query(400, 300), reference(1000, 800);
  tp::RegistrationPrior prior;
  prior.query_to_reference = {0.5, 0, 400, 300};  // the query's centre at (499.75, 374.75)
  // Unknown translation or no factor: the whole reference.
  EXPECT_EQ(tp::registrationCrop(prior, query, reference, 2.0), cv::Rect(0, 0, 1000, 800));
  prior.translation_known = true;
  EXPECT_EQ(tp::registrationCrop(prior, query, reference, 0.0), cv::Rect(0, 0, 1000, 800));
  // Twice the footprint's (turned) width, square, about the predicted centre.
  const cv::Rect crop = tp::registrationCrop(prior, query, reference, 2.0);
  EXPECT_EQ(crop.width, 400);
  EXPECT_EQ(crop.height, 400);
  EXPECT_NEAR(crop.x + 0.5 * crop.width, 499.75, 1.0);
  EXPECT_NEAR(crop.y + 0.5 * crop.height, 374.75, 1.0);
  // A larger scale hypothesis gets a larger crop about the same point; 90 degrees turns it.
  tp::RegistrationPrior larger = prior;
  larger.query_to_reference.scale *= 1.2;
  const cv::Point2d c(0.5 * (query.width - 1), 0.5 * (query.height - 1));
  const cv::Point2d shift = prior.query_to_reference.apply(c) - larger.query_to_reference.apply(c);
  larger.query_to_reference.tx += shift.x;
  larger.query_to_reference.ty += shift.y;
  EXPECT_TRUE((tp::registrationCrop(larger, query, reference, 2.0) & crop) == crop);
  tp::RegistrationPrior turned = prior;
  turned.query_to_reference.rotation_rad = M_PI / 2;
  EXPECT_NEAR(tp::registrationCrop(turned, query, reference, 2.0).width, 300, 1);
  // Clipped to the image, empty when (nearly) outside it.
  prior.query_to_reference.tx = 850;
  EXPECT_EQ(tp::registrationCrop(prior, query, reference, 2.0).br().x, 1000);
  prior.query_to_reference.tx = 1200;
  EXPECT_TRUE(tp::registrationCrop(prior, query, reference, 2.0).empty());
}

TEST(Registration, SyntheticMultimodalCloseup) {
  world::CloseupConfig c;
  c.target_rotation_deg = 8;
  c.target_modality = world::Modality::kAlbedo;
  const auto pair = world::renderCloseup(c);
  ASSERT_TRUE(pair) << pair.error();
  const tp::Similarity truth = tp::Similarity::fromAffine(pair->A_target_context).inverse();
  // Scale and rotation roughly known, and where the arm camera looks to within 10 px: the context
  // view is cropped around it, else the close-up is too small in it.
  tp::RegistrationPrior prior;
  prior.query_to_reference = {truth.scale * 1.03, truth.rotation_rad + 0.03, truth.tx + 10, truth.ty - 5};
  prior.translation_known = true;
  auto o = options("seqslam");
  o.reference_crop_factor = 2;
  const tp::Registration reg = tp::makeRegistrar(o)->registerImages(pair->target, pair->context, prior);
  ASSERT_TRUE(reg.ok()) << reg.message;
  EXPECT_LT(tp::cornerError(reg.query_to_reference.matrix(), truth.matrix(), pair->target.cols, pair->target.rows),
            10.0);
}

// Real multimodal pairs (RGB onto near-infrared; ../shared/data/vis_nir_registration), a slice:
// one pair per scene.
TEST(Registration, RealVisibleOntoNearInfrared) {
  const std::string root = std::string(PP_SHARED_DATA_DIR) + "/vis_nir_registration";
  if (!std::filesystem::is_directory(root)) GTEST_SKIP() << "no VIS-NIR pairs in " << root << " (../shared/data)";
  for (const std::string scene : {"field", "forest", "indoor"}) {
    const std::string stem = root + "/" + scene + "/" + (scene == "indoor" ? "0000" : "0001");
    const cv::Mat rgb = cv::imread(stem + "_rgb.jpg"), nir = cv::imread(stem + "_nir.jpg", cv::IMREAD_GRAYSCALE);
    std::ifstream in(stem + "_nir.txt");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (char& c : text)
      if (c == '[' || c == ']') c = ' ';
    std::istringstream numbers(text);
    Eigen::Matrix<double, 2, 3> truth;
    for (int i = 0; i < 6; ++i) numbers >> truth(i / 3, i % 3);
    ASSERT_FALSE(rgb.empty() || nir.empty() || numbers.fail()) << stem;
    expectRegisters(*tp::makeRegistrar(options("seqslam")), rgb, nir, truth, stem);
  }
}

// Real SRIF pairs (visible onto thermal at night, optical onto infrared), the first of each set,
// where intensity SeqSLAM registers few (README): with MIND.
TEST(Registration, RealVisibleOntoThermalWithMind) {
  const std::string root = std::string(PP_SHARED_DATA_DIR) + "/srif_multimodal";
  if (!std::filesystem::is_directory(root)) GTEST_SKIP() << "no SRIF pairs in " << root << " (../shared/data)";
  auto o = options("seqslam");
  o.seqslam.representation = "mind";
  const auto registrar = tp::makeRegistrar(o);
  for (const std::string set : {"Nighttime", "Optical-Infrared"}) {
    const std::string stem = root + "/" + set + "/";
    const cv::Mat a = cv::imread(stem + "pair1_1.jpg"), b = cv::imread(stem + "pair1_2.jpg");
    std::ifstream in(stem + "gt_1.txt");
    Eigen::Matrix<double, 2, 3> truth;
    for (int i = 0; i < 6; ++i) in >> truth(i / 3, i % 3);
    ASSERT_FALSE(a.empty() || b.empty() || in.fail()) << stem;
    expectRegisters(*registrar, a, b, truth, stem);
  }
}
