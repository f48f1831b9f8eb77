#include "planetary_perception/toolpoint_servoing/registration.h"

#include <chrono>
#include <cmath>
#include <vector>

#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "planetary_perception/toolpoint_servoing/msac.h"
#include "registrars.h"

namespace planetary_perception::toolpoint {

cv::Point2d Similarity::apply(const cv::Point2d& p) const {
  const double c = scale * std::cos(rotation_rad), s = scale * std::sin(rotation_rad);
  return {c * p.x - s * p.y + tx, s * p.x + c * p.y + ty};
}

Similarity Similarity::inverse() const {
  Similarity inv{1.0 / scale, -rotation_rad, 0, 0};
  const cv::Point2d t = inv.apply({tx, ty});
  inv.tx = -t.x;
  inv.ty = -t.y;
  return inv;
}

Similarity Similarity::compose(const Similarity& other) const {
  Similarity out{scale * other.scale, std::remainder(rotation_rad + other.rotation_rad, 2 * M_PI), 0, 0};
  const cv::Point2d t = apply({other.tx, other.ty});
  out.tx = t.x;
  out.ty = t.y;
  return out;
}

Similarity Similarity::about(const cv::Point2d& p, double new_scale, double new_rotation_rad) const {
  Similarity out{new_scale, new_rotation_rad, 0, 0};
  const cv::Point2d at = apply(p), moved = out.apply(p);
  out.tx = at.x - moved.x;
  out.ty = at.y - moved.y;
  return out;
}

Eigen::Matrix<double, 2, 3> Similarity::matrix() const {
  const double c = scale * std::cos(rotation_rad), s = scale * std::sin(rotation_rad);
  Eigen::Matrix<double, 2, 3> A;
  A << c, -s, tx, s, c, ty;
  return A;
}

Similarity Similarity::fromAffine(const Eigen::Matrix<double, 2, 3>& A) {
  // The nearest s R to the linear part: mean of its two "rotation-like" combinations.
  const double a = 0.5 * (A(0, 0) + A(1, 1)), b = 0.5 * (A(1, 0) - A(0, 1));
  return {std::hypot(a, b), std::atan2(b, a), A(0, 2), A(1, 2)};
}

double cornerError(const Eigen::Matrix<double, 2, 3>& A, const Eigen::Matrix<double, 2, 3>& B, int width, int height) {
  double worst = 0;
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(0, 0), Eigen::Vector2d(width - 1, 0), Eigen::Vector2d(0, height - 1),
                                   Eigen::Vector2d(width - 1, height - 1)}) {
    const Eigen::Vector3d h(p.x(), p.y(), 1.0);
    worst = std::max(worst, (A * h - B * h).norm());
  }
  return worst;
}

const char* toString(RegistrationStatus status) {
  switch (status) {
    case RegistrationStatus::kSuccess:
      return "success";
    case RegistrationStatus::kTooFewCorrespondences:
      return "too few correspondences";
    case RegistrationStatus::kNoConsensus:
      return "no consensus";
    case RegistrationStatus::kCriteriaFailed:
      return "match criteria failed";
    case RegistrationStatus::kBadInput:
      return "bad input";
  }
  return "unknown";
}

std::string RegistrationOptions::problem() const {
  if (method != "seqslam" && method != "sift" && method != "orb" && method != "akaze")
    return "method must be seqslam, sift, orb or akaze, not '" + method + "'";
  if (max_dimension_px < 64 || max_dimension_px > 4096) return "max_dimension_px must be in [64, 4096]";
  const SeqSlamOptions& q = seqslam;
  if (q.patch_norm_size < 3 || q.patch_norm_size % 2 == 0) return "seqslam.patch_norm_size must be odd and >= 3";
  if (!(q.patch_norm_min_std > 0)) return "seqslam.patch_norm_min_std must be positive";
  if (!(q.border_fraction >= 0 && q.border_fraction < 0.4)) return "seqslam.border_fraction must be in [0, 0.4)";
  if (q.patch_size < 5 || q.patch_size % 2 == 0) return "seqslam.patch_size must be odd and >= 5";
  if (q.trajectory_points < 1) return "seqslam.trajectory_points must be >= 1";
  if (q.trajectory_length < 0 || (q.trajectory_points > 1 && q.trajectory_length % (q.trajectory_points - 1) != 0))
    return "seqslam.trajectory_length must be a non-negative multiple of trajectory_points - 1";
  if (q.trajectory_step < 1) return "seqslam.trajectory_step must be >= 1";
  if (q.difference != "ssd" && q.difference != "sad") return "seqslam.difference must be ssd or sad";
  if (q.representation != "intensity" && q.representation != "gradient" && q.representation != "mind")
    return "seqslam.representation must be intensity, gradient or mind";
  if (q.search_radius_px < 0) return "seqslam.search_radius_px must be >= 0";
  if (q.threads < 0) return "seqslam.threads must be >= 0";
  if (features.max_features < 10) return "features.max_features must be >= 10";
  if (!(features.ratio > 0 && features.ratio <= 1)) return "features.ratio must be in (0, 1]";
  if (passes < 1 || passes > 3) return "passes must be 1, 2 or 3";
  if (!(reference_crop_factor >= 0)) return "reference_crop_factor must be >= 0";
  if (!(max_reference_ratio >= 1 && max_reference_ratio <= 4)) return "max_reference_ratio must be in [1, 4]";
  if (!(rotation_search_deg >= 0 && rotation_search_deg <= 45)) return "rotation_search_deg must be in [0, 45]";
  if (!(rotation_step_deg > 0)) return "rotation_step_deg must be positive";
  if (scale_steps < 0 || scale_steps > 3) return "scale_steps must be in [0, 3]";
  if (!(scale_step > 1 && scale_step < 2)) return "scale_step must be in (1, 2)";
  if (msac.iterations < 1) return "msac.iterations must be >= 1";
  if (!(msac.threshold_px > 0)) return "msac.threshold_px must be positive";
  if (!(criteria.max_scale_deviation > 0)) return "criteria.max_scale_deviation must be positive";
  if (!(criteria.max_rotation_deg > 0)) return "criteria.max_rotation_deg must be positive";
  if (!(criteria.max_translation_px > 0)) return "criteria.max_translation_px must be positive";
  if (criteria.min_inliers < 2) return "criteria.min_inliers must be >= 2";
  return "";
}

cv::Rect registrationCrop(const RegistrationPrior& prior, cv::Size query_size, cv::Size reference_size,
                          double crop_factor) {
  const cv::Rect whole(cv::Point(0, 0), reference_size);
  if (!(crop_factor > 0) || !prior.translation_known) return whole;
  const Similarity& p = prior.query_to_reference;
  const double c = std::abs(std::cos(p.rotation_rad)), s = std::abs(std::sin(p.rotation_rad));
  const cv::Point2d centre = p.apply({0.5 * (query_size.width - 1), 0.5 * (query_size.height - 1)});
  const double half = 0.5 * crop_factor * p.scale * (c * query_size.width + s * query_size.height);
  const cv::Rect crop =
      whole & cv::Rect(static_cast<int>(std::floor(centre.x - half)), static_cast<int>(std::floor(centre.y - half)),
                       static_cast<int>(std::ceil(2 * half)), static_cast<int>(std::ceil(2 * half)));
  return crop.width < 32 || crop.height < 32 ? cv::Rect() : crop;
}

std::unique_ptr<Registrar> makeRegistrar(const RegistrationOptions& options, std::string* error) {
  if (const std::string why = options.problem(); !why.empty()) {
    if (error) *error = why;
    return nullptr;
  }
  return options.method == "seqslam" ? detail::makeSeqSlamRegistrar(options) : detail::makeFeatureRegistrar(options);
}

namespace detail {

namespace {

Result<cv::Mat> toGreyFloat(const cv::Mat& image, const char* which) {
  if (image.empty()) return Result<cv::Mat>::failure(std::string(which) + " image is empty");
  if (image.cols < 32 || image.rows < 32)
    return Result<cv::Mat>::failure(std::string(which) + " image is smaller than 32 x 32");
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 1)
    grey = image;
  else
    return Result<cv::Mat>::failure(std::string(which) + " image must have 1 or 3 channels");
  cv::Mat out;
  if (grey.depth() == CV_8U)
    grey.convertTo(out, CV_32F, 1.0 / 255);
  else if (grey.depth() == CV_16U)
    grey.convertTo(out, CV_32F, 1.0 / 65535);
  else
    return Result<cv::Mat>::failure(std::string(which) + " image must be 8- or 16-bit");
  return Result<cv::Mat>::success(out);
}

// Resizes with area averaging when shrinking (no aliasing), bilinear when enlarging.
cv::Mat resized(const cv::Mat& image, double factor) {
  if (std::abs(factor - 1.0) < 1e-9) return image.clone();
  cv::Mat out;
  const cv::Size size(std::max(1, static_cast<int>(std::lround(image.cols * factor))),
                      std::max(1, static_cast<int>(std::lround(image.rows * factor))));
  cv::resize(image, out, size, 0, 0, factor < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

// query and reference: grey CV_32F (toGreyFloat).
Result<Prepared> prepare(const cv::Mat& query, const cv::Mat& reference, const RegistrationPrior& prior,
                         int max_dimension, double crop_factor, double max_reference_ratio) {
  const Similarity& p = prior.query_to_reference;
  if (!(p.scale > 1e-3 && p.scale < 1e3) || !std::isfinite(p.rotation_rad))
    return Result<Prepared>::failure("prior scale must be in (0.001, 1000) and its rotation finite");

  const double c = std::abs(std::cos(p.rotation_rad)), s = std::abs(std::sin(p.rotation_rad));
  const cv::Rect crop = registrationCrop(prior, query.size(), reference.size(), crop_factor);
  if (crop.empty()) return Result<Prepared>::failure("the prior puts the query outside the reference");
  // The query keeps its axes (its trajectories need its whole area); the reference is brought to
  // the query's scale and orientation by the prior's inverse, in a canvas that holds it all. The
  // larger of the two then gets max_dimension pixels.
  const double rw = (c * crop.width + s * crop.height) / p.scale, rh = (s * crop.width + c * crop.height) / p.scale;
  // The query sets the working size (its trajectories are the correspondences), the reference
  // follows by the same ratio up to max_reference_ratio times max_dimension (1: the paper's rule,
  // the larger image gets max_dimension: a close-up would then shrink to few trajectories).
  const double r = max_dimension / std::max({double(query.cols), double(query.rows), rw / max_reference_ratio,
                                             rh / max_reference_ratio});

  Prepared out;
  out.query = resized(query, r);
  out.query_to_working = {0.5 * (double(out.query.cols) / query.cols + double(out.query.rows) / query.rows), 0, 0, 0};
  // Scale first (area-averaged), then rotate about the centre.
  const double f = r / p.scale;
  const cv::Mat small = resized(reference(crop), f);
  const Similarity small_from_crop{0.5 * (double(small.cols) / crop.width + double(small.rows) / crop.height), 0, 0, 0};
  const cv::Size canvas(std::max(1, static_cast<int>(std::ceil(r * rw))),
                        std::max(1, static_cast<int>(std::ceil(r * rh))));
  const cv::Point2d turned =
      Similarity{1.0, -p.rotation_rad, 0, 0}.apply({0.5 * (small.cols - 1), 0.5 * (small.rows - 1)});
  const Similarity small_to_canvas{1.0, -p.rotation_rad, 0.5 * (canvas.width - 1) - turned.x,
                                   0.5 * (canvas.height - 1) - turned.y};
  out.reference_to_working =
      small_to_canvas.compose(small_from_crop).compose(Similarity{1, 0, -double(crop.x), -double(crop.y)});
  if (std::abs(p.rotation_rad) < 1e-9) {
    out.reference = cv::Mat::zeros(canvas, CV_32F);
    const cv::Rect inside(0, 0, std::min(small.cols, canvas.width), std::min(small.rows, canvas.height));
    small(inside).copyTo(out.reference(inside));
    out.reference_to_working = small_from_crop.compose(Similarity{1, 0, -double(crop.x), -double(crop.y)});
  } else {
    cv::Mat M;
    cv::eigen2cv(Eigen::Matrix<double, 2, 3>(small_to_canvas.matrix()), M);
    cv::warpAffine(small, out.reference, M, canvas, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  }
  out.predicted = out.reference_to_working.compose(p).compose(out.query_to_working.inverse());
  return Result<Prepared>::success(std::move(out));
}
}  // namespace

Registration CorrespondenceRegistrar::registerImages(const cv::Mat& query_in, const cv::Mat& reference_in,
                                                     const RegistrationPrior& prior) const {
  const auto start = std::chrono::steady_clock::now();
  Registration out;
  out.method = options_.method;
  // Grey once, for every hypothesis and pass.
  const auto query_grey = toGreyFloat(query_in, "query");
  const auto reference_grey = toGreyFloat(reference_in, "reference");
  if (!query_grey || !reference_grey) {
    out.message = !query_grey ? query_grey.error() : reference_grey.error();
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;  // kBadInput
  }
  const cv::Mat &query = *query_grey, &reference = *reference_grey;
  const int hypotheses = static_cast<int>(std::floor(options_.rotation_search_deg / options_.rotation_step_deg + 1e-9));
  // A hypothesis turns and scales the prior about the query's centre, where the prior puts it
  // (the reference is cropped about that point when the translation is known).
  const cv::Point2d centre(0.5 * (query.cols - 1), 0.5 * (query.rows - 1));
  const auto hypothesis = [&](int scale_k, double rotation_rad) {
    RegistrationPrior h = prior;
    const Similarity& p = prior.query_to_reference;
    h.query_to_reference =
        p.about(centre, p.scale * std::pow(options_.scale_step, scale_k), p.rotation_rad + rotation_rad);
    return h;
  };
  // Scale levels in the order tried: 0, -1, +1, -2, +2, ...
  std::vector<int> levels{0};
  for (int j = 1; j <= options_.scale_steps; ++j) levels.insert(levels.end(), {-j, j});
  const auto rank = [](const Registration& r) { return std::pair(r.ok(), r.inliers); };
  RegistrationPrior judged = prior;  // what the chosen registration is judged against
  bool first = true;
  for (std::size_t level = 0; level < levels.size(); ++level) {
    const int j = levels[level];
    if (options_.scale_search_on_failure && level % 2 == 1 && out.ok()) break;  // before the next +-k pair
    // With scale_about_hypothesis, the criteria judge the scale against this hypothesis (the rotation
    // and translation still against the prior).
    const RegistrationPrior against = options_.criteria.scale_about_hypothesis ? hypothesis(j, 0.0) : prior;
    for (int k = -hypotheses; k <= hypotheses; ++k) {
      Registration candidate =
          registerOnce(query, reference, hypothesis(j, k * options_.rotation_step_deg * M_PI / 180), against);
      if (first || rank(candidate) > rank(out)) {
        out = std::move(candidate);
        judged = against;
      }
      first = false;
    }
  }
  // Later passes pre-warp by the estimate so far.
  for (int pass = 1; pass < options_.passes; ++pass) {
    if (out.status != RegistrationStatus::kSuccess && out.status != RegistrationStatus::kCriteriaFailed) break;
    // An estimate far off the prior is no prior to pre-warp by (the criteria reject it anyway).
    if (!(out.residual.scale > 0.5 && out.residual.scale < 2)) break;
    Registration next = registerOnce(query, reference, RegistrationPrior{out.query_to_reference, true}, judged);
    // A later pass that finds nothing keeps the earlier, more telling, failure.
    if (next.ok() || (!out.ok() && next.status == RegistrationStatus::kCriteriaFailed)) out = std::move(next);
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

Registration CorrespondenceRegistrar::registerOnce(const cv::Mat& query, const cv::Mat& reference,
                                                   const RegistrationPrior& working,
                                                   const RegistrationPrior& prior) const {
  const auto start = std::chrono::steady_clock::now();
  Registration out;
  out.method = options_.method;
  auto finish = [&](RegistrationStatus status, std::string message) {
    out.status = status;
    out.message = std::move(message);
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
  };
  const auto images = prepare(query, reference, working, options_.max_dimension_px, options_.reference_crop_factor,
                              options_.max_reference_ratio);
  if (!images) return finish(RegistrationStatus::kBadInput, images.error());

  const std::vector<Correspondence> matches = correspond(*images, working.translation_known);
  out.correspondences = static_cast<int>(matches.size());
  const MatchCriteria& crit = options_.criteria;
  if (out.correspondences < crit.min_inliers)
    return finish(RegistrationStatus::kTooFewCorrespondences,
                  std::to_string(out.correspondences) + " correspondences, need " + std::to_string(crit.min_inliers));
  const auto msac = estimateSimilarityMsac(matches, options_.msac);
  if (!msac) return finish(RegistrationStatus::kNoConsensus, msac.error());
  out.inliers = static_cast<int>(msac->inliers.size());

  // Back to full-resolution pixels.
  const Similarity query_from_working = images->query_to_working.inverse();
  const Similarity reference_from_working = images->reference_to_working.inverse();
  out.query_to_reference = reference_from_working.compose(msac->model).compose(images->query_to_working);
  out.residual = prior.query_to_reference.inverse().compose(out.query_to_reference);
  for (int i : msac->inliers) {
    Correspondence c = matches[i];
    c.query = cv::Point2f(query_from_working.apply(c.query));
    c.reference = cv::Point2f(reference_from_working.apply(c.reference));
    out.inlier_matches.push_back(c);
  }
  if (out.inliers < crit.min_inliers)
    return finish(RegistrationStatus::kNoConsensus,
                  std::to_string(out.inliers) + " MSAC inliers, need " + std::to_string(crit.min_inliers));

  char why[160];
  const double rotation_deg = out.residual.rotation_rad * 180 / M_PI;
  if (std::abs(out.residual.scale - 1) > crit.max_scale_deviation) {
    std::snprintf(why, sizeof why, "scale %.3f after pre-scaling, allowed 1 +- %.3f", out.residual.scale,
                  crit.max_scale_deviation);
    return finish(RegistrationStatus::kCriteriaFailed, why);
  }
  if (std::abs(rotation_deg) >= crit.max_rotation_deg) {
    std::snprintf(why, sizeof why, "rotation %.1f deg after pre-rotation, allowed under %.1f", rotation_deg,
                  crit.max_rotation_deg);
    return finish(RegistrationStatus::kCriteriaFailed, why);
  }
  if (prior.translation_known) {
    const cv::Point2d centre(0.5 * (query.cols - 1), 0.5 * (query.rows - 1));
    const cv::Point2d d = out.query_to_reference.apply(centre) - prior.query_to_reference.apply(centre);
    if (std::hypot(d.x, d.y) > crit.max_translation_px) {
      std::snprintf(why, sizeof why, "query centre %.0f px from where the known motion puts it, allowed %.0f",
                    std::hypot(d.x, d.y), crit.max_translation_px);
      return finish(RegistrationStatus::kCriteriaFailed, why);
    }
  }
  return finish(RegistrationStatus::kSuccess, "");
}

}  // namespace detail

}  // namespace planetary_perception::toolpoint
