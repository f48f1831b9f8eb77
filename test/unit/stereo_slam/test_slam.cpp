// The whole SLAM on rendered sequences with exact poses: a traverse tracked within centimetres,
// a loop whose drift shrinks when it closes, relocalization after blind frames, bad images
// refused without harm, and identical results from two runs.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/stereo_slam/place_recognition.h"
#include "planetary_perception/stereo_slam/slam.h"
#include "rendered_sequence.h"

namespace planetary_perception::stereo_slam {
namespace {

const world::Scene& site() {
  static const world::Scene s = testing::smallSite();
  return s;
}

// 60 frames (12 s at 5 Hz, about 5 m) of a loop of radius 4 m, camera ahead, no pans.
const testing::RenderedSequence& traverse() {
  static const testing::RenderedSequence s = [] {
    world::SequenceConfig cfg;
    cfg.loop_radius_x_m = cfg.loop_radius_y_m = 4.0;
    cfg.max_frames = 60;
    cfg.pan_every_m = 0;
    return testing::renderSequence(site(), cfg);
  }();
  return s;
}

struct SlamRun {
  Trajectory trajectory;
  std::vector<FrameResult> results;
  int loops = 0;
  int keyframes = 0;
};

SlamRun runSlam(const testing::RenderedSequence& s, const SlamOptions& o, std::size_t frames = 0) {
  auto slam = StereoSlam::create(s.camera, o);
  EXPECT_TRUE(slam.ok()) << slam.error();
  if (!slam) return {};
  slam.value()->setInitialPose(s.truth.front().pose);
  SlamRun r;
  const std::size_t n = frames ? std::min(frames, s.left.size()) : s.left.size();
  for (std::size_t i = 0; i < n; ++i) {
    auto fr = slam.value()->process(s.truth[i].stamp_ns, s.left[i], s.right[i]);
    EXPECT_TRUE(fr.ok()) << fr.error();
    r.results.push_back(fr.ok() ? *fr : FrameResult{});
  }
  r.trajectory = slam.value()->trajectory();
  r.loops = slam.value()->loopsClosed();
  r.keyframes = slam.value()->map().keyframeCount();
  return r;
}

double maxPositionError(const Trajectory& estimate, const Trajectory& truth) {
  const Associated a = associate(estimate, truth);
  double worst = 0;
  for (std::size_t i = 0; i < a.estimate.size(); ++i)
    worst = std::max(worst, (a.estimate[i].translation() - a.truth[i].translation()).norm());
  return worst;
}

TEST(StereoSlam, TracksARenderedTraverseWithinCentimetres) {
  const auto& s = traverse();
  for (const char* type : {"akaze", "orb"}) {
    SlamOptions o;
    o.features.type = type;
    const SlamRun r = runSlam(s, o);
    ASSERT_EQ(r.trajectory.size(), s.left.size()) << type << ": every frame tracked";
    const Associated a = associate(r.trajectory, s.truth);
    auto ate = absoluteTrajectoryError(a);
    ASSERT_TRUE(ate.ok()) << ate.error();
    EXPECT_LT(ate->rmse_m, 0.03) << type;
    // In the map frame set by the first pose (no alignment): the drift over ~5 m.
    EXPECT_LT(maxPositionError(r.trajectory, s.truth), 0.08) << type;
    EXPECT_GT(r.keyframes, 3) << type;
    EXPECT_LT(r.keyframes, 50) << type;
    for (const FrameResult& f : r.results) {
      EXPECT_EQ(f.state, TrackingState::kTracking);
      EXPECT_GT(f.tracked, 50);
      EXPECT_TRUE(f.covariance.allFinite());
      EXPECT_GT(f.covariance.diagonal().minCoeff(), 0.0);
    }
  }
}

// Replays are deterministic: two runs give bit-identical poses, each in its own process as two
// replays into the node are (the heap differs; see bundle_adjustment.cpp for why that mattered).
TEST(StereoSlam, TwoRunsGiveIdenticalPoses) {
  const auto& s = traverse();
  const auto poses = [&] {
    std::vector<double> out;
    for (const auto& p : runSlam(s, SlamOptions{}, 25).trajectory)
      out.insert(out.end(), p.pose.matrix().data(), p.pose.matrix().data() + 16);
    return out;
  };
  const auto inChild = [&] {
    int fd[2];
    if (pipe(fd) != 0) return std::vector<double>{};
    const pid_t pid = fork();
    if (pid == 0) {
      close(fd[0]);
      const std::vector<double> v = poses();
      const std::size_t n = v.size();
      bool ok = write(fd[1], &n, sizeof n) == sizeof n;
      ok = ok && write(fd[1], v.data(), n * sizeof(double)) == static_cast<ssize_t>(n * sizeof(double));
      _exit(ok ? 0 : 1);
    }
    close(fd[1]);
    std::size_t n = 0;
    std::vector<double> v;
    if (read(fd[0], &n, sizeof n) == sizeof n) {
      v.resize(n);
      std::size_t got = 0;
      while (got < n * sizeof(double)) {
        const ssize_t r = read(fd[0], reinterpret_cast<char*>(v.data()) + got, n * sizeof(double) - got);
        if (r <= 0) break;
        got += static_cast<std::size_t>(r);
      }
      if (got != n * sizeof(double)) v.clear();
    }
    close(fd[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    return v;
  };
  const std::vector<double> a = inChild(), b = inChild();
  ASSERT_EQ(a.size(), 25u * 16u);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
  // And a second run in this process (as after the node's reset) too.
  const std::vector<double> c = poses();
  ASSERT_EQ(c.size(), a.size());
  EXPECT_EQ(std::memcmp(a.data(), c.data(), a.size() * sizeof(double)), 0);
}

TEST(StereoSlam, RelocalizesAfterBlindFrames) {
  const auto& s = traverse();
  auto slam = StereoSlam::create(s.camera, SlamOptions{});
  ASSERT_TRUE(slam.ok());
  slam.value()->setInitialPose(s.truth.front().pose);
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(slam.value()->process(s.truth[i].stamp_ns, s.left[i], s.right[i]).ok());
  const cv::Mat black = cv::Mat::zeros(s.left[0].size(), CV_8UC1);
  for (int i = 20; i < 23; ++i) {
    auto r = slam.value()->process(s.truth[i].stamp_ns, black, black);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->state, TrackingState::kLost);
    EXPECT_FALSE(r->message.empty());
  }
  auto back = slam.value()->process(s.truth[23].stamp_ns, s.left[23], s.right[23]);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->state, TrackingState::kTracking) << back->message;
  EXPECT_TRUE(back->relocalized);
  EXPECT_LT((back->T_map_cam.translation() - s.truth[23].pose.translation()).norm(), 0.05);
}

TEST(StereoSlam, RefusesBadImagesAndKeepsItsState) {
  const auto& s = traverse();
  auto slam = StereoSlam::create(s.camera, SlamOptions{});
  ASSERT_TRUE(slam.ok());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(slam.value()->process(s.truth[i].stamp_ns, s.left[i], s.right[i]).ok());
  const int keyframes = slam.value()->map().keyframeCount();
  cv::Mat small;
  cv::resize(s.left[3], small, cv::Size(), 0.5, 0.5);
  EXPECT_NE(slam.value()->process(1, small, small).error().find("camera"), std::string::npos);
  EXPECT_NE(slam.value()->process(1, cv::Mat(), s.right[3]).error().find("empty"), std::string::npos);
  cv::Mat wide;
  s.left[3].convertTo(wide, CV_16U);
  EXPECT_NE(slam.value()->process(1, wide, wide).error().find("8-bit"), std::string::npos);
  EXPECT_EQ(slam.value()->map().keyframeCount(), keyframes);
  EXPECT_EQ(slam.value()->state(), TrackingState::kTracking);
  EXPECT_TRUE(slam.value()->process(s.truth[3].stamp_ns, s.left[3], s.right[3]).ok());
  EXPECT_EQ(slam.value()->trajectory().size(), 4u);
}

TEST(StereoSlam, InvalidOptionsAndVocabularyAreRefused) {
  const auto& s = traverse();
  SlamOptions o;
  o.tracking.keyframe_ratio = 0;
  EXPECT_NE(StereoSlam::create(s.camera, o).error().find("keyframe_ratio"), std::string::npos);
  SlamOptions v;
  v.loop.vocabulary = "/nonexistent/vocabulary.yml.gz";
  EXPECT_NE(StereoSlam::create(s.camera, v).error().find("/nonexistent/vocabulary.yml.gz"), std::string::npos);
}

// A whole loop (radius 3 m, about 19 m): the pose graph must pull the end onto the start.
TEST(StereoSlam, ClosingTheLoopCorrectsTheDrift) {
  world::SequenceConfig cfg;
  cfg.loop_radius_x_m = cfg.loop_radius_y_m = 3.0;
  cfg.rate_hz = 2.5;
  cfg.pan_every_m = 0;
  const testing::RenderedSequence s = testing::renderSequence(site(), cfg);
  // The vocabulary of this test: trained on every fourth frame of the loop itself.
  const FeatureExtractor ex(FeatureOptions{});
  std::vector<cv::Mat> images;
  for (std::size_t i = 0; i < s.left.size(); i += 4) images.push_back(ex.extract(s.left[i]).descriptors);
  auto vocabulary = Vocabulary::train(images, 8, 3, 1);
  ASSERT_TRUE(vocabulary.ok()) << vocabulary.error();
  const std::string path = ::testing::TempDir() + "/pp_slam_loop_vocabulary.yml.gz";
  ASSERT_TRUE(vocabulary->save(path).ok());

  SlamOptions open;
  open.loop.enabled = false;
  SlamOptions closed;
  closed.loop.vocabulary = path;
  closed.loop.min_keyframe_separation = 10;
  const SlamRun a = runSlam(s, open), b = runSlam(s, closed);
  ASSERT_EQ(b.trajectory.size(), s.left.size());
  EXPECT_EQ(a.loops, 0);
  EXPECT_GE(b.loops, 1);
  // The drift of the last frame, in the map frame fixed by the first.
  const auto endError = [&](const Trajectory& t) {
    return (t.back().pose.translation() - s.truth.back().pose.translation()).norm();
  };
  const double length = pathLength([&] {
    std::vector<Pose> p;
    for (const auto& x : s.truth) p.push_back(x.pose);
    return p;
  }());
  std::printf("loop %.1f m: end drift %.3f m open, %.3f m closed (%d loops)\n", length, endError(a.trajectory),
              endError(b.trajectory), b.loops);
  EXPECT_LT(endError(b.trajectory), 0.005 * length);
  EXPECT_LE(endError(b.trajectory), endError(a.trajectory));
}

}  // namespace
}  // namespace planetary_perception::stereo_slam
