// The depot map (format, checks, feature cache) and the localizer (reference choice, Eq. 5 with
// its covariance) on a small map of rendered reference pairs with exact ground truth.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/camera_info_io.h"
#include "planetary_perception/common/labels.h"
#include "planetary_perception/tube_localization/localizer.h"
#include "rendered_depot.h"

using namespace planetary_perception;
using namespace planetary_perception::tube_localization;
namespace fs = std::filesystem;
using planetary_perception::testing::depot;

namespace {

std::string readText(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeTextFile(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

class DepotMapTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    info_ = new std::pair<CameraInfo, CameraInfo>(world::stereoCameraInfo(depot().rig, "grasshopper"));
    master_ = (fs::temp_directory_path() / ("pp_depot_map_" + std::to_string(::getpid()))).string();
    fs::remove_all(master_);
    fs::create_directories(master_);
    DepotMap map;
    map.folder = master_;
    // Three references around the tube, 1 m away, 1.3 m high: south-east, south, south-west.
    const Eigen::Vector3d tube = depot().scene.T_map_tube->translation();
    int k = 0;
    for (const double angle : {-60.0, -90.0, -120.0}) {
      const double a = angle * M_PI / 180;
      const Eigen::Vector3d eye = tube + Eigen::Vector3d(std::cos(a), std::sin(a), 0) + Eigen::Vector3d(0, 0, 1.3);
      DepotReference ref;
      ref.id = "ref" + std::to_string(k++);
      ref.T_map_cam = world::lookAt(eye, tube);
      const auto pair = depot().render(ref.T_map_cam);
      ref.left = ref.id + "_left.png", ref.right = ref.id + "_right.png";
      ref.mask_left = ref.id + "_mask_left.png", ref.mask_right = ref.id + "_mask_right.png";
      ref.camera_info_left = "left.yaml", ref.camera_info_right = "right.yaml";
      cv::imwrite(map.path(ref.left), pair.left.image);
      cv::imwrite(map.path(ref.right), pair.right.image);
      cv::imwrite(map.path(ref.mask_left), cv::Mat(pair.left.labels == labels::kRock));
      cv::imwrite(map.path(ref.mask_right), cv::Mat(pair.right.labels == labels::kRock));
      map.references.push_back(ref);
    }
    writeCameraInfoYaml(info_->first, map.path("left.yaml"));
    writeCameraInfoYaml(info_->second, map.path("right.yaml"));
    map.tubes.push_back({"3", *depot().scene.T_map_tube});
    ASSERT_TRUE(saveDepotMap(map).ok());
  }
  static void TearDownTestSuite() {
    fs::remove_all(master_);
    delete info_;
  }

  // Each test works on its own copy of the map (caches and corruptions stay local).
  void SetUp() override {
    folder_ = master_ + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(folder_);
    fs::copy(master_, folder_, fs::copy_options::recursive);
  }
  void TearDown() override { fs::remove_all(folder_); }

  /// A Fetch view from eye towards the tube; masks: rock (or sand only).
  static std::pair<StereoObservation, Pose> fetchView(const Eigen::Vector3d& offset, bool rocks = true) {
    const Eigen::Vector3d tube = depot().scene.T_map_tube->translation();
    const Pose T_map_cam = world::lookAt(tube + offset, tube);
    const auto pair = depot().render(T_map_cam);
    const int cls = rocks ? labels::kRock : labels::kSand;
    return {{pair.left.image, pair.right.image, pair.left.labels == cls, pair.right.labels == cls}, T_map_cam};
  }

  static std::pair<CameraInfo, CameraInfo>* info_;
  static std::string master_;
  std::string folder_;
};

std::pair<CameraInfo, CameraInfo>* DepotMapTest::info_ = nullptr;
std::string DepotMapTest::master_;

void replaceInFile(const std::string& path, const std::string& from, const std::string& to) {
  std::string text = readText(path);
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  writeTextFile(path, text.replace(at, from.size(), to));
}

}  // namespace

TEST_F(DepotMapTest, LoadsWhatWasSaved) {
  const auto map = loadDepotMap(folder_);
  ASSERT_TRUE(map.ok()) << map.error();
  ASSERT_EQ(map->references.size(), 3u);
  EXPECT_EQ(map->references[1].id, "ref1");
  EXPECT_EQ(map->frame_id, "map");
  EXPECT_EQ(map->references[1].info_left.width, 612);
  ASSERT_EQ(map->tubes.size(), 1u);
  EXPECT_EQ(map->tubes[0].id, "3");
  EXPECT_LT(poseDistance(map->tubes[0].T_map_tube, *depot().scene.T_map_tube).translation_m, 1e-12);
  const auto im = loadReferenceImages(*map, map->references[0]);
  ASSERT_TRUE(im.ok()) << im.error();
  EXPECT_EQ(im->mask_left.type(), CV_8UC1);
}

TEST_F(DepotMapTest, RefusesBrokenMapsNamingWhatIsWrong) {
  const std::string index = folder_ + "/depot_map.yaml";
  const std::string original = readText(index);
  const auto expectError = [&](const std::string& needle) {
    const auto map = loadDepotMap(folder_);
    ASSERT_FALSE(map.ok());
    EXPECT_NE(map.error().find(needle), std::string::npos) << map.error();
    writeTextFile(index, original);
  };
  fs::remove(folder_ + "/ref1_mask_right.png");
  expectError("ref1_mask_right.png does not exist");
  fs::copy(master_ + "/ref1_mask_right.png", folder_ + "/ref1_mask_right.png");

  replaceInFile(index, "id: ref2", "id: ref0");
  expectError("'ref0' appears twice");
  replaceInFile(index, "frame_id: map", "frame_id: map\nextra: 1");
  expectError("extra");
  replaceInFile(index, "version: 1", "version: 2");
  expectError("version");
  fs::remove(index);
  expectError("depot_map.yaml");
}

TEST_F(DepotMapTest, ReferenceImagesOfTheWrongSizeAreRefused) {
  const auto map = loadDepotMap(folder_);
  ASSERT_TRUE(map.ok()) << map.error();
  cv::imwrite(folder_ + "/ref0_right.png", cv::Mat(100, 120, CV_8UC1, cv::Scalar(0)));
  const auto im = loadReferenceImages(*map, map->references[0]);
  ASSERT_FALSE(im.ok());
  EXPECT_NE(im.error().find("ref0_right.png: 120x100 but its camera_info says 612x512"), std::string::npos)
      << im.error();
}

TEST_F(DepotMapTest, FeaturesAreCachedAndRecomputedWhenTheirSourcesChange) {
  const auto map = loadDepotMap(folder_);
  ASSERT_TRUE(map.ok()) << map.error();
  const DepotReference& ref = map->references[0];
  const auto first = referenceFeatures(*map, ref);
  ASSERT_TRUE(first.ok()) << first.error();
  EXPECT_FALSE(first->from_cache);
  EXPECT_TRUE(first->note.empty()) << first->note;
  ASSERT_GT(first->features.left.keypoints.size(), 50u);
  EXPECT_TRUE(fs::exists(folder_ + "/features/ref0.yml.gz"));

  const auto second = referenceFeatures(*map, ref);
  ASSERT_TRUE(second.ok()) << second.error();
  EXPECT_TRUE(second->from_cache);
  // The cache gives back exactly what was detected.
  for (auto [a, b] : {std::pair{&first->features.left, &second->features.left},
                      std::pair{&first->features.right, &second->features.right}}) {
    ASSERT_EQ(a->keypoints.size(), b->keypoints.size());
    for (std::size_t k = 0; k < a->keypoints.size(); ++k) {
      EXPECT_EQ(a->keypoints[k].pt, b->keypoints[k].pt);
      EXPECT_EQ(a->keypoints[k].size, b->keypoints[k].size);
      EXPECT_EQ(a->keypoints[k].angle, b->keypoints[k].angle);
    }
    EXPECT_EQ(cv::norm(a->descriptors, b->descriptors, cv::NORM_INF), 0.0);
  }

  // Other options or another mask: recomputed, saying why.
  FeatureOptions other;
  other.contrast_threshold = 0.03;
  const auto third = referenceFeatures(*map, ref, other);
  ASSERT_TRUE(third.ok());
  EXPECT_FALSE(third->from_cache);
  EXPECT_NE(third->note.find("other feature options"), std::string::npos) << third->note;
  cv::imwrite(folder_ + "/ref0_mask_left.png", cv::Mat(512, 612, CV_8UC1, cv::Scalar(255)));
  const auto fourth = referenceFeatures(*map, ref, other);
  ASSERT_TRUE(fourth.ok());
  EXPECT_FALSE(fourth->from_cache);
  EXPECT_NE(fourth->note.find("the images or masks changed"), std::string::npos) << fourth->note;

  // The light channel's features have a file of their own: both stay cached side by side.
  const FeatureOptions light = LightChannelOptions{}.features({});
  ASSERT_TRUE(referenceFeatures(*map, ref, light).ok());
  EXPECT_TRUE(fs::exists(folder_ + "/features/ref0.log_highpass.yml.gz"));
  const auto again = referenceFeatures(*map, ref, light);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->from_cache);
  EXPECT_TRUE(referenceFeatures(*map, ref, other)->from_cache);
}

TEST_F(DepotMapTest, TubePoseOfEq5AndItsCovarianceAgainstHandValues) {
  // A reference camera 2 m east of the map origin, yawed; the Fetch camera 10 cm to its right.
  const Pose T_map_ref = poseFromXyzRpy({2, 0, 1}, {0.1, -0.2, 0.7});
  const Pose T_ref_fetch = poseFromXyzRpy({0.1, 0, 0}, {0, 0.05, 0});
  const DepotTube tube{"7", poseFromXyzRpy({2.5, 0.5, 0}, {0, 0, 1.2})};
  MotionResult m;
  m.T_i_j = T_ref_fetch;
  m.covariance.setZero();
  m.covariance.bottomRightCorner<3, 3>() = Eigen::Vector3d(1e-6, 4e-6, 9e-6).asDiagonal();
  const TubePose t = tubeInCamera(m, T_map_ref, tube);
  EXPECT_EQ(t.id, "7");
  const Pose expected = T_ref_fetch.inverse() * T_map_ref.inverse() * tube.T_map_tube;
  EXPECT_LT(poseDistance(t.T_cam_tube, expected).translation_m, 1e-12);
  // A translation e of T_ref_fetch moves the tube by -R^T e in the Fetch frame and does not turn it.
  const Eigen::Matrix3d Rt = T_ref_fetch.linear().transpose();
  const Eigen::Matrix3d expected_tt = Rt * m.covariance.bottomRightCorner<3, 3>() * Rt.transpose();
  EXPECT_LT((t.covariance.bottomRightCorner<3, 3>() - expected_tt).norm(), 1e-12);
  EXPECT_LT((t.covariance.topLeftCorner<3, 3>().norm()), 1e-15);
}

TEST_F(DepotMapTest, LocalizesTheFetchCameraAndTheTubeWithAndWithoutAPrior) {
  auto map = loadDepotMap(folder_);
  ASSERT_TRUE(map.ok()) << map.error();
  auto localizer = Localizer::create(*map, {});
  ASSERT_TRUE(localizer.ok()) << localizer.error();
  // The Fetch camera 1.1 m south-south-west of the tube, 1.4 m high: nearest to ref1 (south).
  const auto [obs, T_map_fetch] = fetchView({-0.25, -1.05, 1.4});
  EXPECT_EQ(localizer->nearestReference(T_map_fetch), 1u);
  const Pose truth = T_map_fetch.inverse() * *depot().scene.T_map_tube;

  for (const bool with_prior : {false, true}) {
    const auto loc =
        with_prior ? localizer->localize(depot().rig, obs, T_map_fetch) : localizer->localize(depot().rig, obs);
    ASSERT_TRUE(loc.ok()) << loc.error();
    EXPECT_EQ(map->references[loc->reference].id, "ref1");
    EXPECT_EQ(loc->attempts.size(), with_prior ? 1u : 3u);
    ASSERT_EQ(loc->tubes.size(), 1u);
    const TubePose& tube = loc->tubes[0];
    const auto error = poseDistance(tube.T_cam_tube, truth);
    std::printf("%s prior: %d inliers, tube error %.2f mm, %.3f deg, sigma %.2f mm\n", with_prior ? "with" : "without",
                loc->motion.inliers, 1e3 * error.translation_m, error.rotation_rad * 180 / M_PI,
                1e3 * std::sqrt(tube.covariance.bottomRightCorner<3, 3>().trace()));
    EXPECT_LT(error.translation_m, 0.005);
    // The tf chain closes: map -> Fetch camera -> tube is the map's tube.
    EXPECT_LT(poseDistance(loc->T_map_cam * tube.T_cam_tube, *depot().scene.T_map_tube).translation_m, 1e-9);
    EXPECT_GT(tube.covariance.diagonal().minCoeff(), 0.0);
  }
}

TEST_F(DepotMapTest, SandOnlyFailsWithEveryReferencesReason) {
  auto localizer = Localizer::create(*loadDepotMap(folder_), {});
  ASSERT_TRUE(localizer.ok()) << localizer.error();
  const auto obs = fetchView({-0.25, -1.05, 1.4}, false).first;
  const auto loc = localizer->localize(depot().rig, obs);
  ASSERT_FALSE(loc.ok());
  for (const char* id : {"[ref0: ", "[ref1: ", "[ref2: "}) EXPECT_NE(loc.error().find(id), std::string::npos) << id;
  EXPECT_NE(loc.error().find("6 needed"), std::string::npos) << loc.error();
}

TEST_F(DepotMapTest, BadObservationsAreRefused) {
  auto localizer = Localizer::create(*loadDepotMap(folder_), {});
  ASSERT_TRUE(localizer.ok()) << localizer.error();
  StereoObservation obs = fetchView({-0.25, -1.05, 1.4}).first;
  obs.right = obs.right(cv::Rect(0, 0, 300, 200)).clone();
  const auto loc = localizer->localize(depot().rig, obs);
  ASSERT_FALSE(loc.ok());
  EXPECT_NE(loc.error().find("differ in size"), std::string::npos) << loc.error();
  LocalizerOptions bad;
  bad.matching.ratio = 1.5;
  const auto refused = Localizer::create(*loadDepotMap(folder_), bad);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().find("matching.ratio"), std::string::npos) << refused.error();
  LocalizerOptions dark;
  dark.light_channel.preprocess = "none";  // the plain channel twice
  const auto twice = Localizer::create(*loadDepotMap(folder_), dark);
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.error().find("light_channel.preprocess"), std::string::npos) << twice.error();
}
