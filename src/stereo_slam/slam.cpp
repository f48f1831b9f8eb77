#include "planetary_perception/stereo_slam/slam.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

namespace planetary_perception::stereo_slam {

namespace {

using Clock = std::chrono::steady_clock;

// Keypoints of an image binned in square cells, for the projection search.
class KeypointGrid {
 public:
  KeypointGrid(const std::vector<cv::KeyPoint>& kps, const cv::Size& size, int cell = 16)
      : cell_(cell), cols_((size.width + cell - 1) / cell), rows_((size.height + cell - 1) / cell) {
    bins_.resize(static_cast<std::size_t>(cols_ * rows_));
    for (std::size_t i = 0; i < kps.size(); ++i) {
      const int cx = std::clamp(static_cast<int>(kps[i].pt.x) / cell_, 0, cols_ - 1);
      const int cy = std::clamp(static_cast<int>(kps[i].pt.y) / cell_, 0, rows_ - 1);
      bins_[static_cast<std::size_t>(cy * cols_ + cx)].push_back(static_cast<int>(i));
    }
  }
  template <typename F>
  void forEachNear(const Eigen::Vector2d& px, double radius, F&& f) const {
    const int x0 = std::max(0, static_cast<int>((px.x() - radius) / cell_));
    const int x1 = std::min(cols_ - 1, static_cast<int>((px.x() + radius) / cell_));
    const int y0 = std::max(0, static_cast<int>((px.y() - radius) / cell_));
    const int y1 = std::min(rows_ - 1, static_cast<int>((px.y() + radius) / cell_));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        for (int i : bins_[static_cast<std::size_t>(y * cols_ + x)]) f(i);
  }

 private:
  int cell_, cols_, rows_;
  std::vector<std::vector<int>> bins_;
};

double octaveSigma(const cv::KeyPoint& k) { return std::pow(1.2, std::clamp(k.octave & 0xff, 0, 10)); }

}  // namespace

struct StereoSlam::Impl {
  StereoCamera camera;
  SlamOptions options;
  FeatureExtractor extractor;
  Vocabulary vocabulary;
  KeyframeDatabase database;
  SlamMap map;
  TrackingState state = TrackingState::kNotInitialized;
  Pose initial = Pose::Identity();

  // Motion model and the last frame.
  Pose last_T_map_cam = Pose::Identity();
  Pose velocity = Pose::Identity();  // T_last_current of the last step
  bool have_velocity = false;
  int reference_keyframe = -1;
  int frames_since_keyframe = 0;
  int loops = 0;
  int last_loop_keyframe = -1000000;

  struct FrameRecord {
    std::int64_t stamp_ns;
    int keyframe;   // reference keyframe
    Pose T_kf_cam;  // pose relative to it, so that corrections of the keyframe carry over
  };
  std::vector<FrameRecord> records;

  Impl(const StereoCamera& c, const SlamOptions& o) : camera(c), options(o), extractor(o.features) {}

  // The current frame while it is processed.
  struct Frame {
    std::int64_t stamp_ns;
    cv::Mat left, right;  // grey
    ImageFeatures right_features;
    StereoFeatures features;
    std::vector<int> points;             // per left keypoint: matched map point or -1
    std::vector<int> visible;            // map points that projected into the image in the last search
    std::unique_ptr<KeypointGrid> grid;  // left keypoints, for the projection searches
    Pose T_map_cam;
  };

  Result<FrameResult> process(std::int64_t stamp_ns, const cv::Mat& left, const cv::Mat& right);
  StereoFeatures stereoFeatures(Frame& f, const cv::Mat& disparity) const;
  void initialize(Frame& f, FrameResult& r);
  int searchByProjection(Frame& f, const Pose& T_map_cam_guess, const std::vector<int>& candidates,
                         double radius) const;
  std::vector<int> localPoints() const;
  int referenceTracked() const;
  bool estimatePose(Frame& f, const Pose& guess, FrameResult& r, int min_inliers, bool ransac);
  void makeKeyframe(Frame& f, FrameResult& r);
  bool relocalize(Frame& f, FrameResult& r);
  bool detectLoop(int kf, FrameResult& r);
  // Matches a frame's features to the points of keyframe kf and its covisible neighbours by
  // descriptor; returns (feature, point) pairs.
  std::vector<std::pair<int, int>> matchToKeyframePoints(const StereoFeatures& features, int kf) const;
  /// PnP RANSAC, then (refine) motion-only refinement; without it the RANSAC pose and inliers.
  Result<PoseRefinement> verifyPnp(const StereoFeatures& features, const std::vector<std::pair<int, int>>& matches,
                                   double inlier_px, int min_inliers, bool refine = true) const;
  std::vector<PoseObservation> observationsOf(const StereoFeatures& features,
                                              const std::vector<std::pair<int, int>>& matches) const;
};

// ---- front end ---------------------------------------------------------------------------------

StereoFeatures StereoSlam::Impl::stereoFeatures(Frame& f, const cv::Mat& disparity) const {
  StereoFeatures s = matchStereo(f.features.left, f.right_features, options.stereo, disparity);
  refineStereoSubpixel(s, f.left, f.right);
  return s;
}

void StereoSlam::Impl::initialize(Frame& f, FrameResult& r) {
  f.T_map_cam = initial;
  f.points.assign(f.features.left.keypoints.size(), -1);
  makeKeyframe(f, r);
  const int created = map.keyframe(reference_keyframe).tracked;
  if (created < options.tracking.min_init_points) {
    map.clear();
    database.clear();
    reference_keyframe = -1;
    r.keyframe = false;
    r.keyframe_id = -1;
    r.disparity.release();
    r.message = "not enough stereo points to start the map (" + std::to_string(created) + " of " +
                std::to_string(options.tracking.min_init_points) + ")";
    return;
  }
  state = TrackingState::kTracking;
  last_T_map_cam = f.T_map_cam;
  have_velocity = false;
  r.state = state;
  r.T_map_cam = f.T_map_cam;
  r.tracked = created;
  r.covariance = Matrix6d::Identity() * 1e-9;
  if (!map.keyframe(0).bow.empty()) database.add(0, map.keyframe(0).bow);  // later keyframes after their loop check
  r.message = "map started with " + std::to_string(created) + " points";
}

int StereoSlam::Impl::referenceTracked() const {
  // The paper's rule counted as ORB-SLAM counts: the reference keyframe's points that another
  // keyframe has confirmed (all of them while the map has one keyframe). Its own fresh stereo
  // points would otherwise make every next frame fall under the ratio.
  const int min_observations = map.keyframeCount() == 1 ? 1 : 2;
  int n = 0;
  for (int p : map.keyframe(reference_keyframe).points)
    if (p >= 0 && !map.point(p).bad && static_cast<int>(map.point(p).observations.size()) >= min_observations) ++n;
  return n;
}

std::vector<int> StereoSlam::Impl::localPoints() const {
  std::set<int> keyframes;
  const int ref = reference_keyframe;
  keyframes.insert(ref);
  for (const auto& [k, n] : map.covisible(ref, 15)) {
    if (static_cast<int>(keyframes.size()) >= options.tracking.local_keyframes) break;
    keyframes.insert(k);
  }
  for (int k = ref - 1; k >= 0 && static_cast<int>(keyframes.size()) < options.tracking.local_keyframes; --k)
    keyframes.insert(k);
  std::set<int> points;
  for (int k : keyframes)
    for (int p : map.keyframe(k).points)
      if (p >= 0 && !map.point(p).bad) points.insert(p);
  return {points.begin(), points.end()};
}

int StereoSlam::Impl::searchByProjection(Frame& f, const Pose& T_map_cam_guess, const std::vector<int>& candidates,
                                         double radius) const {
  if (!f.grid) f.grid = std::make_unique<KeypointGrid>(f.features.left.keypoints, f.left.size());
  const KeypointGrid& grid = *f.grid;
  const Pose T_cam_map = T_map_cam_guess.inverse();
  // The rectified pinhole projection inline: this runs for every local point several times a frame.
  const PinholeCamera& c = camera.left();
  const double fx = c.fx(), fy = c.fy(), cx = c.cx(), cy = c.cy();
  const double w = c.width() - 0.5, h = c.height() - 0.5;
  const auto& kps = f.features.left.keypoints;
  std::vector<int> best_distance(kps.size(), std::numeric_limits<int>::max());
  f.points.assign(kps.size(), -1);
  f.visible.clear();
  for (int p : candidates) {
    const MapPoint& mp = map.point(p);
    const Eigen::Vector3d pc = T_cam_map * mp.position;
    if (pc.z() < options.tracking.min_depth_m) continue;
    const Eigen::Vector2d uv(fx * pc.x() / pc.z() + cx, fy * pc.y() / pc.z() + cy);
    if (uv.x() < -0.5 || uv.y() < -0.5 || uv.x() >= w || uv.y() >= h) continue;
    const Eigen::Vector2d* px = &uv;
    f.visible.push_back(p);
    int best = std::numeric_limits<int>::max(), second = best, best_i = -1;
    grid.forEachNear(*px, radius, [&](int i) {
      const cv::KeyPoint& k = kps[static_cast<std::size_t>(i)];
      if ((Eigen::Vector2d(k.pt.x, k.pt.y) - *px).squaredNorm() > radius * radius) return;
      const int h = hamming(mp.descriptor, 0, f.features.left.descriptors, i);
      if (h < best) {
        second = best;
        best = h;
        best_i = i;
      } else if (h < second) {
        second = h;
      }
    });
    if (best_i < 0 || best > options.tracking.max_hamming) continue;
    if (second != std::numeric_limits<int>::max() && best > options.tracking.match_ratio * second) continue;
    if (best < best_distance[static_cast<std::size_t>(best_i)]) {
      best_distance[static_cast<std::size_t>(best_i)] = best;
      f.points[static_cast<std::size_t>(best_i)] = p;
    }
  }
  return static_cast<int>(std::count_if(f.points.begin(), f.points.end(), [](int p) { return p >= 0; }));
}

std::vector<PoseObservation> StereoSlam::Impl::observationsOf(const StereoFeatures& features,
                                                              const std::vector<std::pair<int, int>>& matches) const {
  std::vector<PoseObservation> obs;
  obs.reserve(matches.size());
  for (const auto& [i, p] : matches) {
    const cv::KeyPoint& k = features.left.keypoints[static_cast<std::size_t>(i)];
    obs.push_back({map.point(p).position, Eigen::Vector2d(k.pt.x, k.pt.y),
                   static_cast<double>(features.u_right[static_cast<std::size_t>(i)]), octaveSigma(k)});
  }
  return obs;
}

Result<PoseRefinement> StereoSlam::Impl::verifyPnp(const StereoFeatures& features,
                                                   const std::vector<std::pair<int, int>>& matches, double inlier_px,
                                                   int min_inliers, bool refine) const {
  if (static_cast<int>(matches.size()) < min_inliers)
    return Result<PoseRefinement>::failure("too few matches (" + std::to_string(matches.size()) + ")");
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (const auto& [i, p] : matches) {
    const Eigen::Vector3d& x = map.point(p).position;
    object.emplace_back(x.x(), x.y(), x.z());
    const cv::Point2f& u = features.left.keypoints[static_cast<std::size_t>(i)].pt;
    image.emplace_back(u.x, u.y);
  }
  cv::Mat K;
  cv::eigen2cv(camera.left().K(), K);
  cv::Mat rvec, tvec, inliers;
  const bool ok = cv::solvePnPRansac(object, image, K, cv::Mat(), rvec, tvec, false, options.tracking.pnp_iterations,
                                     static_cast<float>(inlier_px), 0.99, inliers, cv::SOLVEPNP_AP3P);
  if (!ok || inliers.rows < min_inliers)
    return Result<PoseRefinement>::failure("PnP RANSAC found " + std::to_string(ok ? inliers.rows : 0) + " inliers, " +
                                           std::to_string(min_inliers) + " needed");
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  Eigen::Vector3d te;
  cv::cv2eigen(R, Re);
  cv::cv2eigen(tvec, te);
  const Pose T_cam_map = makePose(Re, te);
  if (!refine) {
    PoseRefinement p;
    p.T_map_cam = T_cam_map.inverse();
    p.covariance = Matrix6d::Identity();
    p.inlier.assign(matches.size(), false);
    for (int k = 0; k < inliers.rows; ++k) p.inlier[static_cast<std::size_t>(inliers.at<int>(k))] = true;
    p.inliers = inliers.rows;
    return Result<PoseRefinement>::success(std::move(p));
  }
  auto refined = refinePose(observationsOf(features, matches), T_cam_map.inverse(), camera,
                            options.bundle_adjustment.huber_px, inlier_px);
  if (!refined) return refined;
  if (refined->inliers < min_inliers)
    return Result<PoseRefinement>::failure("refinement kept " + std::to_string(refined->inliers) + " inliers, " +
                                           std::to_string(min_inliers) + " needed");
  return refined;
}

bool StereoSlam::Impl::estimatePose(Frame& f, const Pose& guess, FrameResult& r, int min_inliers, bool ransac) {
  std::vector<std::pair<int, int>> matches;
  for (std::size_t i = 0; i < f.points.size(); ++i)
    if (f.points[i] >= 0) matches.emplace_back(static_cast<int>(i), f.points[i]);
  Result<PoseRefinement> refined = Result<PoseRefinement>::failure("");
  if (ransac) {
    // The RANSAC pose only: the caller searches again from it and refines once (Ceres is the cost).
    refined = verifyPnp(f.features, matches, options.tracking.pnp_inlier_px, min_inliers, false);
  } else {
    if (static_cast<int>(matches.size()) >= min_inliers)
      refined = refinePose(observationsOf(f.features, matches), guess, camera, options.bundle_adjustment.huber_px,
                           options.tracking.pnp_inlier_px);
    else
      refined = Result<PoseRefinement>::failure("too few matches (" + std::to_string(matches.size()) + ")");
  }
  if (!refined || refined->inliers < min_inliers) {
    r.message = refined ? "only " + std::to_string(refined->inliers) + " inliers" : refined.error();
    return false;
  }
  for (std::size_t m = 0; m < matches.size(); ++m)
    if (!refined->inlier[m]) f.points[static_cast<std::size_t>(matches[m].first)] = -1;
  f.T_map_cam = refined->T_map_cam;
  r.covariance = refined->covariance;
  r.tracked = refined->inliers;
  return true;
}

// ---- keyframes and the back end ---------------------------------------------------------------

void StereoSlam::Impl::makeKeyframe(Frame& f, FrameResult& r) {
  Keyframe kf;
  kf.stamp_ns = f.stamp_ns;
  kf.T_map_cam = f.T_map_cam;
  cv::Mat disparity;
  if (options.keyframe_disparity && options.stereo.use_disparity) {
    // Dense disparity only here (the paper's choice, to limit cost): it accepts the stereo matches
    // that the ratio test finds ambiguous, so the keyframe creates more points.
    disparity = computeDisparity(f.left, f.right, options.disparity);
    f.features = stereoFeatures(f, disparity);
  }
  kf.features = f.features;
  if (options.keep_keyframe_images) {
    kf.image = f.left.clone();
    kf.disparity = disparity.empty() ? computeDisparity(f.left, f.right, options.disparity) : disparity;
  }
  if (!vocabulary.empty()) kf.bow = vocabulary.transform(kf.features.left.descriptors);
  const int id = map.addKeyframe(std::move(kf));
  Keyframe& k = map.keyframe(id);
  int tracked = 0;
  for (std::size_t i = 0; i < f.points.size(); ++i)
    if (f.points[i] >= 0) {
      map.addObservation(f.points[i], id, static_cast<int>(i));
      ++tracked;
    }
  // New points from the stereo matches that observe none yet.
  int created = 0;
  for (std::size_t i = 0; i < k.features.u_right.size(); ++i) {
    if (k.points[i] >= 0 || k.features.u_right[i] < 0) continue;
    const cv::KeyPoint& kp = k.features.left.keypoints[i];
    const auto p = camera.triangulate(Eigen::Vector2d(kp.pt.x, kp.pt.y), kp.pt.x - k.features.u_right[i]);
    if (!p || p->z() < options.tracking.min_depth_m || p->z() > options.tracking.max_depth_m) continue;
    MapPoint mp;
    mp.position = k.T_map_cam * *p;
    mp.descriptor = k.features.left.descriptors.row(static_cast<int>(i)).clone();
    mp.reference_keyframe = id;
    const int pid = map.addPoint(std::move(mp));
    map.addObservation(pid, id, static_cast<int>(i));
    f.points[i] = pid;
    ++created;
  }
  map.keyframe(id).tracked = tracked + created;
  reference_keyframe = id;
  frames_since_keyframe = 0;
  r.keyframe = true;
  r.keyframe_id = id;
  r.disparity = disparity;
  if (id > 0) {
    auto ba = localBundleAdjustment(map, id, camera, options.bundle_adjustment);
    if (ba) f.T_map_cam = map.keyframe(id).T_map_cam;
    // Points that are rarely found where they should be seen are most likely wrong matches.
    for (int p = 0; p < map.pointCount(); ++p) {
      MapPoint& mp = map.point(p);
      if (!mp.bad && mp.visible >= 10 && mp.found < 0.25 * mp.visible) mp.bad = true;
    }
  }
}

std::vector<std::pair<int, int>> StereoSlam::Impl::matchToKeyframePoints(const StereoFeatures& features, int kf) const {
  std::set<int> points;
  std::vector<int> keyframes{kf};
  for (const auto& [k, n] : map.covisible(kf, 15)) {
    if (keyframes.size() >= 5) break;
    keyframes.push_back(k);
  }
  for (int k : keyframes)
    for (int p : map.keyframe(k).points)
      if (p >= 0 && !map.point(p).bad) points.insert(p);
  if (points.empty() || features.left.descriptors.empty()) return {};
  std::vector<int> ids(points.begin(), points.end());
  cv::Mat descriptors;
  for (int p : ids) descriptors.push_back(map.point(p).descriptor);
  cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(features.left.descriptors, descriptors, knn, 2);
  std::vector<std::pair<int, int>> out;
  std::vector<int> taken(ids.size(), -1);
  for (const auto& m : knn) {
    if (m.empty() || m[0].distance > options.tracking.max_hamming) continue;
    if (m.size() > 1 && m[0].distance > 0.8f * m[1].distance) continue;
    if (taken[static_cast<std::size_t>(m[0].trainIdx)] >= 0) continue;
    taken[static_cast<std::size_t>(m[0].trainIdx)] = m[0].queryIdx;
    out.emplace_back(m[0].queryIdx, ids[static_cast<std::size_t>(m[0].trainIdx)]);
  }
  return out;
}

bool StereoSlam::Impl::relocalize(Frame& f, FrameResult& r) {
  std::vector<int> candidates;
  if (!vocabulary.empty()) {
    const BowVector bow = vocabulary.transform(f.features.left.descriptors);
    for (const PlaceCandidate& c : database.query(bow, options.loop.min_score * 0.5, {}, 5))
      candidates.push_back(c.keyframe);
  }
  // Without a vocabulary (or beside it), the newest keyframes: most losses are short.
  for (int k = map.keyframeCount() - 1; k >= 0 && k >= map.keyframeCount() - 3; --k)
    if (std::find(candidates.begin(), candidates.end(), k) == candidates.end()) candidates.push_back(k);
  for (int kf : candidates) {
    const auto matches = matchToKeyframePoints(f.features, kf);
    auto refined = verifyPnp(f.features, matches, options.tracking.pnp_inlier_px, options.tracking.min_tracked);
    if (!refined) continue;
    f.T_map_cam = refined->T_map_cam;
    // Track the local map from the recovered pose.
    reference_keyframe = kf;
    searchByProjection(f, f.T_map_cam, localPoints(), options.tracking.search_radius_px);
    if (!estimatePose(f, f.T_map_cam, r, options.tracking.min_tracked, false)) continue;
    r.relocalized = true;
    r.message = "relocalized against keyframe " + std::to_string(kf);
    return true;
  }
  return false;
}

bool StereoSlam::Impl::detectLoop(int kf, FrameResult& r) {
  if (vocabulary.empty() || !options.loop.enabled) return false;
  const Keyframe& k = map.keyframe(kf);
  std::vector<int> exclude;
  for (int j = std::max(0, kf - options.loop.min_keyframe_separation); j <= kf; ++j) exclude.push_back(j);
  for (const auto& [j, n] : map.covisible(kf, 1)) exclude.push_back(j);
  const auto candidates = database.query(k.bow, options.loop.min_score, exclude, 3);
  for (const PlaceCandidate& c : candidates) {
    const auto matches = matchToKeyframePoints(k.features, c.keyframe);
    auto refined = verifyPnp(k.features, matches, options.loop.inlier_px, options.loop.min_inliers);
    if (!refined) continue;
    // The loop: where the old map says this keyframe is. The pose graph spreads the difference
    // over the keyframes between, then the points move with their reference keyframes.
    std::map<int, Pose> poses;
    for (const Keyframe& x : map.keyframes()) poses[x.id] = x.T_map_cam;
    std::vector<PoseGraphEdge> edges = mapGraphEdges(map);
    PoseGraphEdge loop;
    loop.from = c.keyframe;
    loop.to = kf;
    loop.T_from_to = map.keyframe(c.keyframe).T_map_cam.inverse() * refined->T_map_cam;
    loop.information = Matrix6d::Identity() * std::max(1, refined->inliers);
    edges.push_back(loop);
    auto optimized = optimizePoseGraph(poses, edges, 0, options.pose_graph);
    if (!optimized) {
      r.message =
          "loop with keyframe " + std::to_string(c.keyframe) + " found, pose graph failed: " + optimized.error();
      return false;
    }
    correctMap(map, poses);
    // Fuse: this keyframe's features matched to old points observe them from now on.
    for (std::size_t m = 0; m < matches.size(); ++m) {
      if (!refined->inlier[m]) continue;
      const auto [feature, old_point] = matches[m];
      Keyframe& cur = map.keyframe(kf);
      const int mine = cur.points[static_cast<std::size_t>(feature)];
      if (mine == old_point) continue;
      if (mine >= 0) {
        MapPoint& p = map.point(mine);
        if (p.reference_keyframe == kf) p.bad = true;  // a duplicate of the old point
        auto& o = p.observations;
        o.erase(std::remove_if(o.begin(), o.end(), [&](const Observation& x) { return x.keyframe == kf; }), o.end());
      }
      map.addObservation(old_point, kf, feature);
    }
    localBundleAdjustment(map, kf, camera, options.bundle_adjustment);
    ++loops;
    last_loop_keyframe = kf;
    r.loop_closed = true;
    r.message = "loop closed with keyframe " + std::to_string(c.keyframe) + " (" + std::to_string(refined->inliers) +
                " inliers)";
    return true;
  }
  return false;
}

Result<FrameResult> StereoSlam::Impl::process(std::int64_t stamp_ns, const cv::Mat& left_in, const cv::Mat& right_in) {
  const auto start = Clock::now();
  const cv::Size size(camera.left().width(), camera.left().height());
  for (const cv::Mat* m : {&left_in, &right_in}) {
    if (m->empty()) return Result<FrameResult>::failure("empty image");
    if (m->size() != size)
      return Result<FrameResult>::failure("image is " + std::to_string(m->cols) + "x" + std::to_string(m->rows) +
                                          ", the camera " + std::to_string(size.width) + "x" +
                                          std::to_string(size.height));
    if (m->depth() != CV_8U || (m->channels() != 1 && m->channels() != 3))
      return Result<FrameResult>::failure("images must be 8-bit grey or colour");
  }
  Frame f;
  f.stamp_ns = stamp_ns;
  for (auto [in, out] : {std::pair{&left_in, &f.left}, std::pair{&right_in, &f.right}}) {
    if (in->channels() == 3)
      cv::cvtColor(*in, *out, cv::COLOR_BGR2GRAY);
    else
      *out = *in;
  }
  FrameResult r;
  const auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  auto t0 = Clock::now();
  f.features.left = extractor.extract(f.left);
  f.right_features = extractor.extract(f.right);
  r.features_s = since(t0);
  t0 = Clock::now();
  f.features = stereoFeatures(f, cv::Mat());
  r.stereo_s = since(t0);
  t0 = Clock::now();
  r.features = static_cast<int>(f.features.left.keypoints.size());
  if (state == TrackingState::kNotInitialized) {
    initialize(f, r);
  } else {
    bool ok = false;
    if (state == TrackingState::kTracking) {
      const Pose guess = have_velocity ? last_T_map_cam * velocity : last_T_map_cam;
      const std::vector<int> local = localPoints();
      int n = searchByProjection(f, guess, local, options.tracking.search_radius_px);
      if (n < 2 * options.tracking.min_tracked)  // a jolt: widen the search about the last pose
        n = searchByProjection(f, last_T_map_cam, local, 4 * options.tracking.search_radius_px);
      ok = estimatePose(f, guess, r, options.tracking.min_tracked, true);
      if (ok) {
        // Second pass from the refined pose picks up the points the prediction missed.
        searchByProjection(f, f.T_map_cam, local, 0.5 * options.tracking.search_radius_px);
        ok = estimatePose(f, f.T_map_cam, r, options.tracking.min_tracked, false);
      }
    }
    if (!ok) ok = relocalize(f, r);
    if (!ok) {
      state = TrackingState::kLost;
      have_velocity = false;
      if (r.message.empty()) r.message = "tracking lost";
    } else {
      state = TrackingState::kTracking;
      for (std::size_t i = 0; i < f.points.size(); ++i)
        if (f.points[i] >= 0) ++map.point(f.points[i]).found;
      for (int p : f.visible) ++map.point(p).visible;
      velocity = last_T_map_cam.inverse() * f.T_map_cam;
      have_velocity = !r.relocalized;
      ++frames_since_keyframe;
      const TrackingOptions& t = options.tracking;
      const bool few = r.tracked < t.keyframe_ratio * referenceTracked() || r.tracked < t.keyframe_min_tracked;
      const bool due = t.max_keyframe_gap > 0 && frames_since_keyframe >= t.max_keyframe_gap;
      if ((few || due || r.relocalized) && frames_since_keyframe >= t.min_keyframe_gap) {
        r.tracking_s = since(t0);
        t0 = Clock::now();
        makeKeyframe(f, r);
        const int id = reference_keyframe;
        detectLoop(id, r);
        if (!map.keyframe(id).bow.empty()) database.add(id, map.keyframe(id).bow);
        f.T_map_cam = map.keyframe(id).T_map_cam;
        r.mapping_s = since(t0);
      }
      last_T_map_cam = f.T_map_cam;
      r.T_map_cam = f.T_map_cam;
    }
  }
  if (state == TrackingState::kTracking) {
    const Keyframe& ref = map.keyframe(reference_keyframe);
    records.push_back({stamp_ns, reference_keyframe, ref.T_map_cam.inverse() * f.T_map_cam});
  }
  if (r.tracking_s == 0 && r.mapping_s == 0) r.tracking_s = since(t0);
  r.state = state;
  r.stereo_matches = f.features.matched();
  r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return Result<FrameResult>::success(r);
}

// ---- the public class ---------------------------------------------------------------------------

StereoSlam::StereoSlam(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
StereoSlam::~StereoSlam() = default;

Result<std::unique_ptr<StereoSlam>> StereoSlam::create(const StereoCamera& camera, const SlamOptions& options) {
  using R = Result<std::unique_ptr<StereoSlam>>;
  if (const std::string why = options.problem(); !why.empty()) return R::failure("invalid SLAM options: " + why);
  auto impl = std::make_unique<Impl>(camera, options);
  if (!options.loop.vocabulary.empty()) {
    auto vocabulary = Vocabulary::load(options.loop.vocabulary);
    if (!vocabulary) return R::failure(vocabulary.error());
    impl->vocabulary = std::move(vocabulary.value());
    // A vocabulary of other descriptors would match nothing: say so now rather than never close a loop.
    const int bytes = options.features.type == "orb" ? 32 : 61;
    if (impl->vocabulary.descriptorBytes() != bytes)
      return R::failure(options.loop.vocabulary + ": a vocabulary of " +
                        std::to_string(impl->vocabulary.descriptorBytes()) + "-byte descriptors, but " +
                        options.features.type + " descriptors have " + std::to_string(bytes));
  }
  return R::success(std::unique_ptr<StereoSlam>(new StereoSlam(std::move(impl))));
}

Result<FrameResult> StereoSlam::process(std::int64_t stamp_ns, const cv::Mat& left, const cv::Mat& right) {
  return impl_->process(stamp_ns, left, right);
}

void StereoSlam::setInitialPose(const Pose& T_map_cam0) { impl_->initial = T_map_cam0; }

void StereoSlam::reset() {
  Impl& s = *impl_;
  s.map.clear();
  s.database.clear();
  s.records.clear();
  s.state = TrackingState::kNotInitialized;
  s.reference_keyframe = -1;
  s.have_velocity = false;
  s.frames_since_keyframe = 0;
  s.loops = 0;
}

TrackingState StereoSlam::state() const { return impl_->state; }
const SlamMap& StereoSlam::map() const { return impl_->map; }
int StereoSlam::loopsClosed() const { return impl_->loops; }
const StereoCamera& StereoSlam::camera() const { return impl_->camera; }

Trajectory StereoSlam::trajectory() const {
  Trajectory t;
  t.reserve(impl_->records.size());
  for (const auto& r : impl_->records)
    t.push_back({r.stamp_ns, impl_->map.keyframe(r.keyframe).T_map_cam * r.T_kf_cam});
  return t;
}

Trajectory StereoSlam::keyframeTrajectory() const {
  Trajectory t;
  for (const Keyframe& k : impl_->map.keyframes()) t.push_back({k.stamp_ns, k.T_map_cam});
  return t;
}

Status StereoSlam::save(const std::string& folder) const {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) return Status::failure(folder + ": cannot create the folder: " + ec.message());
  if (Status s = writeTum(folder + "/keyframes_tum.txt", keyframeTrajectory()); !s) return s;
  if (Status s = writeTum(folder + "/trajectory_tum.txt", trajectory()); !s) return s;
  const std::string ply = folder + "/map_points.ply";
  std::ofstream out(ply);
  if (!out) return Status::failure(ply + ": cannot write");
  int n = 0;
  for (const MapPoint& p : impl_->map.points()) n += p.bad ? 0 : 1;
  out << "ply\nformat ascii 1.0\nelement vertex " << n
      << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar observations\nend_header\n";
  for (const MapPoint& p : impl_->map.points())
    if (!p.bad)
      out << p.position.x() << ' ' << p.position.y() << ' ' << p.position.z() << ' '
          << std::min<std::size_t>(255, p.observations.size()) << '\n';
  if (!out) return Status::failure(ply + ": write failed");
  return okStatus();
}

}  // namespace planetary_perception::stereo_slam
