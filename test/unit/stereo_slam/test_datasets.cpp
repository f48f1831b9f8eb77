// Stereo datasets: the real EuRoC micro sequence (rectification makes rows agree, the ground
// truth is the rectified left camera's), small EuRoC and KITTI folders written here, the world's
// EuRoC writer, and the failures that name what is missing.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/stereo_slam/datasets.h"
#include "planetary_perception/world/rigs.h"
#include "planetary_perception/world/sequence.h"

using namespace planetary_perception;
using namespace planetary_perception::stereo_slam;
namespace fs = std::filesystem;

namespace {

const std::string kEuroc = std::string(PP_SHARED_DATA_DIR) + "/euroc_v1_01_micro";

fs::path tempFolder(const std::string& name) {
  const fs::path p = fs::path(testing::TempDir()) / ("pp_datasets_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// A random texture, blurred so that it survives interpolation.
cv::Mat texture(int width, int height, unsigned seed) {
  cv::Mat img(height, width, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(img, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(img, img, cv::Size(3, 3), 0);
  return img;
}

std::string rowMajor(const Eigen::Matrix4d& T) {
  std::ostringstream s;
  s.precision(17);
  for (int i = 0; i < 16; ++i) s << (i ? ", " : "") << T(i / 4, i % 4);
  return s.str();
}

struct SyntheticEuroc {
  int width = 96, height = 64, frames = 3;
  double f = 80, baseline = 0.12;
  Pose T_BS0 = poseFromXyzRpy({0.1, -0.05, 0.02}, {-M_PI / 2, 0, -M_PI / 2});  // optical frame on a body
  Pose T_c0_c1 = makePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.12, 0, 0));
  std::int64_t first_stamp = 1'600'000'000'000'000'000LL, period = 50'000'000;
  Pose T_W_B(int i) const { return poseFromXyzRpy({0.3 * i, 0.1 * i, 1.0}, {0, 0, 0.05 * i}); }
};

// The ASL layout as EuRoC writes it, "%YAML:1.0" line included.
void writeEuroc(const fs::path& root, const SyntheticEuroc& s) {
  for (int cam = 0; cam < 2; ++cam) {
    const fs::path dir = root / "mav0" / ("cam" + std::to_string(cam));
    fs::create_directories(dir / "data");
    const Pose T_BS = cam == 0 ? s.T_BS0 : s.T_BS0 * s.T_c0_c1;
    std::ofstream(dir / "sensor.yaml") << "%YAML:1.0\nsensor_type: camera\ncomment: test cam" << cam
                                       << "\nT_BS:\n  cols: 4\n  rows: 4\n  data: [" << rowMajor(T_BS.matrix())
                                       << "]\nrate_hz: 20\nresolution: [" << s.width << ", " << s.height
                                       << "]\ncamera_model: pinhole\nintrinsics: [" << s.f << ", " << s.f << ", "
                                       << 0.5 * (s.width - 1) << ", " << 0.5 * (s.height - 1)
                                       << "] #fu, fv, cu, cv\ndistortion_model: radial-tangential\n"
                                       << "distortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n";
    std::ofstream csv(dir / "data.csv");
    csv << "#timestamp [ns],filename\n";
    for (int i = 0; i < s.frames; ++i) {
      const std::string name = std::to_string(s.first_stamp + i * s.period) + ".png";
      csv << s.first_stamp + i * s.period << "," << name << "\n";
      cv::imwrite((dir / "data" / name).string(), texture(s.width, s.height, 10 * i + cam));
    }
  }
  fs::create_directories(root / "mav0" / "state_groundtruth_estimate0");
  std::ofstream gt(root / "mav0" / "state_groundtruth_estimate0" / "data.csv");
  gt << "#time(ns),px,py,pz,qw,qx,qy,qz,vx,vy,vz,bwx,bwy,bwz,bax,bay,baz\n";
  gt.precision(17);
  for (int i = 0; i < s.frames; ++i) {
    const Pose T = s.T_W_B(i);
    const Eigen::Quaterniond q(T.linear());
    gt << s.first_stamp + i * s.period << "," << T.translation().x() << "," << T.translation().y() << ","
       << T.translation().z() << "," << q.w() << "," << q.x() << "," << q.y() << "," << q.z() << ",0,0,0,0,0,0,0,0,0\n";
  }
}

double medianRowDifference(const cv::Mat& left, const cv::Mat& right, int* matches) {
  const cv::Ptr<cv::ORB> orb = cv::ORB::create(1500);
  std::vector<cv::KeyPoint> kl, kr;
  cv::Mat dl, dr;
  orb->detectAndCompute(left, cv::noArray(), kl, dl);
  orb->detectAndCompute(right, cv::noArray(), kr, dr);
  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_HAMMING).knnMatch(dl, dr, knn, 2);
  std::vector<double> dv;
  for (const auto& m : knn)
    if (m.size() == 2 && m[0].distance < 0.7 * m[1].distance)
      dv.push_back(std::abs(kl[m[0].queryIdx].pt.y - kr[m[0].trainIdx].pt.y));
  *matches = static_cast<int>(dv.size());
  if (dv.empty()) return INFINITY;
  std::nth_element(dv.begin(), dv.begin() + dv.size() / 2, dv.end());
  return dv[dv.size() / 2];
}

}  // namespace

// ---- real EuRoC -------------------------------------------------------------------------------

class EurocReal : public testing::Test {
 protected:
  void SetUp() override {
    if (!fs::is_directory(kEuroc + "/mav0"))
      GTEST_SKIP() << kEuroc << " is absent (the shared EuRoC micro sequence); EuRoC tests skipped";
    auto d = openEuroc(kEuroc);
    ASSERT_TRUE(d.ok()) << d.error();
    dataset = std::move(d.value());
  }
  std::unique_ptr<StereoDataset> dataset;
};

TEST_F(EurocReal, OpensWithEveryFrameAndRectifiedCamera) {
  EXPECT_EQ(dataset->size(), 95u);
  EXPECT_NE(dataset->name().find("euroc_v1_01_micro"), std::string::npos) << dataset->name();
  const StereoCamera& cam = dataset->camera();
  EXPECT_EQ(cam.left().width(), 752);
  EXPECT_EQ(cam.left().height(), 480);
  EXPECT_NEAR(cam.baseline(), 0.110, 0.002);  // the VI sensor's 11 cm
  EXPECT_GT(cam.left().fx(), 300);
  EXPECT_TRUE(cam.left().distortion().empty());
  const auto f = dataset->frame(94);
  ASSERT_TRUE(f.ok()) << f.error();
  EXPECT_EQ(f->left.type(), CV_8UC1);
  EXPECT_EQ(f->left.size(), cv::Size(752, 480));
  EXPECT_EQ(f->right.size(), cv::Size(752, 480));
  EXPECT_EQ(dataset->frame(0)->stamp_ns, 1403715273262142976LL);  // the first of mav0/cam0/data.csv
  EXPECT_NEAR((f->stamp_ns - 1403715273262142976LL) * 1e-9, 94 * 0.05, 1e-3);
}

TEST_F(EurocReal, RectifiedStereoMatchesShareRows) {
  for (std::size_t i : {0u, 47u, 94u}) {
    const auto f = dataset->frame(i);
    ASSERT_TRUE(f.ok()) << f.error();
    int matches = 0;
    const double dv = medianRowDifference(f->left, f->right, &matches);
    EXPECT_GT(matches, 50) << "frame " << i;
    EXPECT_LT(dv, 0.5) << "frame " << i << ": median |v_left - v_right| over " << matches << " ORB matches";
    std::printf("frame %zu: median |v_left - v_right| %.3f px over %d ORB matches\n", i, dv, matches);
  }
  // The raw images do not share rows: the test would notice a rectification left undone.
  const std::string name = std::to_string(dataset->frame(0)->stamp_ns) + ".png";
  const cv::Mat l = cv::imread(kEuroc + "/mav0/cam0/data/" + name, cv::IMREAD_GRAYSCALE);
  const cv::Mat r = cv::imread(kEuroc + "/mav0/cam1/data/" + name, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(l.empty() || r.empty()) << name;
  int matches = 0;
  const double raw = medianRowDifference(l, r, &matches);
  EXPECT_GT(raw, 1.0);
  std::printf("raw frame 0: median |v_left - v_right| %.3f px over %d ORB matches\n", raw, matches);
}

TEST_F(EurocReal, GroundTruthIsTheRectifiedLeftCamera) {
  const Trajectory& truth = dataset->groundTruth();
  ASSERT_EQ(truth.size(), 95u);
  EXPECT_EQ(truth.front().stamp_ns, dataset->frame(0)->stamp_ns);
  // Against the body poses (TUM copy, 10 us stamps, 6 decimals): the camera sits at T_BS(cam0)'s
  // translation in the body, and the right camera one baseline along the rectified x, at T_BS(cam1)'s.
  const auto body = readTum(kEuroc + "/groundtruth_tum.txt");
  ASSERT_TRUE(body.ok()) << body.error();
  const Associated pairs = associate(truth, *body, 100'000);
  ASSERT_EQ(pairs.stamps_ns.size(), 95u);
  const Eigen::Vector3d t_B_cam0(-0.0216401454975, -0.064676986768, 0.00981073058949);
  const Eigen::Vector3d t_B_cam1(-0.0198435579556, 0.0453689425024, 0.00786212447038);
  const Eigen::Vector3d right(dataset->camera().baseline(), 0, 0);
  for (std::size_t i = 0; i < pairs.stamps_ns.size(); ++i) {
    const Pose T_B_rect = pairs.truth[i].inverse() * pairs.estimate[i];
    EXPECT_NEAR((T_B_rect.translation() - t_B_cam0).norm(), 0.0, 1e-4) << i;
    EXPECT_NEAR((T_B_rect * right - t_B_cam1).norm(), 0.0, 1e-4) << i;
    // The rectified camera still looks about where cam0 looks (along the body's z, EuRoC's T_BS).
    EXPECT_GT(T_B_rect.linear().col(2).dot(Eigen::Vector3d::UnitZ()), 0.99) << i;
  }
}

// ---- synthetic EuRoC --------------------------------------------------------------------------

TEST(EurocSynthetic, ReadsBackAnAlreadyRectifiedFolder) {
  const fs::path root = tempFolder("euroc_rectified");
  const SyntheticEuroc s;
  writeEuroc(root, s);
  const auto d = openDataset(root.string());
  ASSERT_TRUE(d.ok()) << d.error();
  const StereoDataset& ds = **d;
  EXPECT_NE(ds.name().find("EuRoC"), std::string::npos) << ds.name();
  ASSERT_EQ(ds.size(), 3u);
  EXPECT_DOUBLE_EQ(ds.camera().left().fx(), s.f);
  EXPECT_DOUBLE_EQ(ds.camera().left().cx(), 0.5 * (s.width - 1));
  EXPECT_NEAR(ds.camera().baseline(), s.baseline, 1e-12);
  EXPECT_DOUBLE_EQ(ds.camera().right().cx(), ds.camera().left().cx());
  for (std::size_t i = 0; i < ds.size(); ++i) {
    const auto f = ds.frame(i);
    ASSERT_TRUE(f.ok()) << f.error();
    EXPECT_EQ(f->stamp_ns, s.first_stamp + static_cast<std::int64_t>(i) * s.period);
    // Already rectified: the images come back untouched.
    EXPECT_EQ(cv::norm(f->left, texture(s.width, s.height, 10 * i), cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(f->right, texture(s.width, s.height, 10 * i + 1), cv::NORM_INF), 0.0);
  }
  ASSERT_EQ(ds.groundTruth().size(), 3u);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR((ds.groundTruth()[i].pose.matrix() - (s.T_W_B(i) * s.T_BS0).matrix()).norm(), 0.0, 1e-9);
  // The mav0 folder itself is accepted too.
  EXPECT_TRUE(openEuroc((root / "mav0").string()).ok());
}

TEST(EurocSynthetic, RectifiesATurnedRightCamera) {
  const fs::path root = tempFolder("euroc_turned");
  SyntheticEuroc s;
  s.T_c0_c1 = makePose(Eigen::AngleAxisd(0.03, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix(),
                       Eigen::Vector3d(0.12, 0.004, -0.002));
  writeEuroc(root, s);
  const auto d = openEuroc(root.string());
  ASSERT_TRUE(d.ok()) << d.error();
  const StereoDataset& ds = **d;
  EXPECT_NEAR(ds.camera().baseline(), s.T_c0_c1.translation().norm(), 1e-9);
  ASSERT_EQ(ds.groundTruth().size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const Pose& T_W_rect = ds.groundTruth()[i].pose;
    EXPECT_NEAR((T_W_rect.translation() - (s.T_W_B(i) * s.T_BS0).translation()).norm(), 0.0, 1e-9);
    const Eigen::Vector3d right_centre = (s.T_W_B(i) * s.T_BS0 * s.T_c0_c1).translation();
    EXPECT_NEAR((T_W_rect * Eigen::Vector3d(ds.camera().baseline(), 0, 0) - right_centre).norm(), 0.0, 1e-9);
  }
  const auto f = ds.frame(0);
  ASSERT_TRUE(f.ok()) << f.error();
  EXPECT_EQ(f->left.size(), cv::Size(s.width, s.height));
}

TEST(EurocSynthetic, ReadsTheWorldsEurocWriter) {
  const fs::path root = tempFolder("euroc_world");
  const StereoCamera rig = world::makeStereo(*world::rigSpec("construction"), 0.25);
  world::SequenceConfig cfg;
  const Pose T_mast_left = poseFromXyzRpy({0.05, 0.1, 0}, {-M_PI / 2, 0, -M_PI / 2});
  auto writer = world::EurocWriter::create(root.string(), rig, cfg, T_mast_left);
  ASSERT_TRUE(writer.ok()) << writer.error();
  std::vector<world::SequenceFrame> frames;
  for (int i = 0; i < 3; ++i) {
    world::SequenceFrame f{cfg.start_stamp_ns + i * 200'000'000LL, poseFromXyzRpy({0.4 * i, 0, 0}, {0, 0, 0.1 * i}),
                           poseFromXyzRpy({0, 0, 1.5}, {0, 0.3, 0.2 * i}), T_mast_left, 0.0};
    world::Renderer::StereoPair pair;
    pair.left.image = texture(rig.left().width(), rig.left().height(), i);
    pair.right.image = texture(rig.left().width(), rig.left().height(), 100 + i);
    ASSERT_TRUE(writer.value().write(f, pair).ok());
    frames.push_back(f);
  }
  ASSERT_TRUE(writer.value().close().ok());
  const auto d = openDataset(root.string());
  ASSERT_TRUE(d.ok()) << d.error();
  const StereoDataset& ds = **d;
  ASSERT_EQ(ds.size(), 3u);
  EXPECT_NEAR(ds.camera().left().fx(), rig.left().fx(), 1e-9);
  EXPECT_NEAR(ds.camera().left().cx(), rig.left().cx(), 1e-9);
  EXPECT_NEAR(ds.camera().left().cy(), rig.left().cy(), 1e-9);
  EXPECT_NEAR(ds.camera().baseline(), rig.baseline(), 1e-9);
  ASSERT_EQ(ds.groundTruth().size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR((ds.groundTruth()[i].pose.matrix() - frames[i].T_map_left().matrix()).norm(), 0.0, 1e-7);
    const auto f = ds.frame(i);
    ASSERT_TRUE(f.ok()) << f.error();
    EXPECT_EQ(cv::norm(f->left, texture(rig.left().width(), rig.left().height(), i), cv::NORM_INF), 0.0);
  }
}

TEST(EurocSynthetic, UnreadableFrameFailsNamingTheFile) {
  const fs::path root = tempFolder("euroc_unreadable");
  const SyntheticEuroc s;
  writeEuroc(root, s);
  const auto d = openEuroc(root.string());
  ASSERT_TRUE(d.ok()) << d.error();
  const fs::path gone = root / "mav0" / "cam1" / "data" / (std::to_string(s.first_stamp + s.period) + ".png");
  fs::remove(gone);
  const auto f = (*d)->frame(1);
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.error().find(gone.string()), std::string::npos) << f.error();
  EXPECT_TRUE((*d)->frame(0).ok());
  EXPECT_FALSE((*d)->frame(3).ok());
}

TEST(EurocSynthetic, BadSensorYamlFailsNamingFileAndKey) {
  const fs::path root = tempFolder("euroc_bad_yaml");
  writeEuroc(root, SyntheticEuroc());
  const fs::path yaml = root / "mav0" / "cam1" / "sensor.yaml";
  std::ofstream(yaml)
      << "%YAML:1.0\nresolution: [96, 64]\nT_BS:\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n";
  const auto d = openEuroc(root.string());
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.error().find(yaml.string()), std::string::npos) << d.error();
  EXPECT_NE(d.error().find("intrinsics"), std::string::npos) << d.error();
}

// ---- KITTI ------------------------------------------------------------------------------------

TEST(KittiSynthetic, ReadsASequenceWithPosesBesideIt) {
  const fs::path root = tempFolder("kitti");
  const fs::path seq = root / "sequences" / "07";
  fs::create_directories(seq / "image_0");
  fs::create_directories(seq / "image_1");
  fs::create_directories(root / "poses");
  std::ofstream(seq / "calib.txt") << "P0: 100 0 60 0 0 100 40 0 0 0 1 0\nP1: 100 0 60 -54 0 100 40 0 0 0 1 0\n"
                                   << "P2: 100 0 60 5 0 100 40 0 0 0 1 0\n";
  std::ofstream times(seq / "times.txt");
  std::ofstream poses(root / "poses" / "07.txt");
  for (int i = 0; i < 4; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "%06d.png", i);
    cv::imwrite((seq / "image_0" / name).string(), texture(120, 80, i));
    cv::imwrite((seq / "image_1" / name).string(), texture(120, 80, 50 + i));
    times << std::scientific << 0.1036 * i << "\n";
    poses << "1 0 0 " << 0.5 * i << " 0 1 0 0 0 0 1 " << 1.5 * i << "\n";
  }
  times.close();
  poses.close();
  const auto d = openDataset(seq.string());
  ASSERT_TRUE(d.ok()) << d.error();
  const StereoDataset& ds = **d;
  EXPECT_NE(ds.name().find("KITTI"), std::string::npos) << ds.name();
  ASSERT_EQ(ds.size(), 4u);
  EXPECT_NEAR(ds.camera().baseline(), 0.54, 1e-12);
  EXPECT_EQ(ds.camera().left().width(), 120);
  EXPECT_EQ(ds.camera().left().height(), 80);
  const auto f = ds.frame(2);
  ASSERT_TRUE(f.ok()) << f.error();
  EXPECT_EQ(f->stamp_ns, 207'200'000);
  EXPECT_EQ(cv::norm(f->right, texture(120, 80, 52), cv::NORM_INF), 0.0);
  ASSERT_EQ(ds.groundTruth().size(), 4u);
  EXPECT_NEAR((ds.groundTruth()[3].pose.translation() - Eigen::Vector3d(1.5, 0, 4.5)).norm(), 0.0, 1e-12);

  // A poses file given explicitly, and one with a bad line.
  std::ofstream(root / "other.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n";
  const auto bad = openKitti(seq.string(), (root / "other.txt").string());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().find("other.txt:2"), std::string::npos) << bad.error();
}

// ---- failures ---------------------------------------------------------------------------------

TEST(DatasetOpen, MissingOrUnknownFolderFailsNamingIt) {
  const std::string missing = "/nonexistent/pp_no_such_dataset";
  const auto a = openDataset(missing);
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().find(missing), std::string::npos) << a.error();
  const fs::path empty = tempFolder("empty");
  const auto b = openDataset(empty.string());
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().find(empty.string()), std::string::npos) << b.error();
  EXPECT_NE(b.error().find("mav0"), std::string::npos) << b.error();
  const auto c = openEuroc(empty.string());
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().find(empty.string()), std::string::npos) << c.error();
  const auto k = openKitti(empty.string());
  ASSERT_FALSE(k.ok());
  EXPECT_NE(k.error().find(empty.string()), std::string::npos) << k.error();
}
