// Image registration for toolpoint servoing (the toolpoint-registration paper, PIXL): a query
// image (the toolpoint camera's view) is registered onto a reference image (the context view the
// target was chosen in) by a 2-D similarity p_reference = s R(theta) p_query + t, estimated by MSAC
// from correspondences that one of several methods proposes: intra-image SeqSLAM (the paper's
// Algorithm 1), SIFT, ORB or AKAZE features.
//
// All methods share the paper's pre-processing: greyscale, pre-scaling by the relative scale known
// from focal lengths and distances (and pre-rotation by a known approximate roll), the larger image
// resized to max_dimension_px and the other by the same ratio. The similarity is reported in the
// pixels of the full-resolution input images.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace planetary_perception::toolpoint {

/// p_to = scale * R(rotation_rad) * p_from + (tx, ty); pixels, u right, v down; rotation
/// counter-clockwise as displayed (from +u towards +v).
struct Similarity {
  double scale = 1, rotation_rad = 0, tx = 0, ty = 0;

  cv::Point2d apply(const cv::Point2d& p) const;
  Similarity inverse() const;
  /// (*this) after other: p -> this(other(p)).
  Similarity compose(const Similarity& other) const;
  /// The similarity of this scale and rotation that maps p where this one does (a scale or
  /// rotation changed about a point, e.g. the view's centre).
  Similarity about(const cv::Point2d& p, double scale, double rotation_rad) const;
  Eigen::Matrix<double, 2, 3> matrix() const;
  /// The similarity nearest a 2x3 affine (its rotation-and-scale part projected on s R).
  static Similarity fromAffine(const Eigen::Matrix<double, 2, 3>& A);
};

/// Largest distance, over the four corners of a width x height image, between two mappings.
double cornerError(const Eigen::Matrix<double, 2, 3>& A, const Eigen::Matrix<double, 2, 3>& B, int width, int height);

struct Correspondence {
  cv::Point2f query, reference;  ///< pixels of the full-resolution images
  float cost = 0;                ///< method's match cost (lower is better), for diagnostics
};

/// What is known before registering: the approximate mapping from query to reference pixels (from
/// focal lengths, distances, the arm's roll and the commanded motion). Its scale and rotation
/// pre-scale and pre-rotate the query; its translation is what the match criteria check against.
struct RegistrationPrior {
  Similarity query_to_reference;   ///< default: same size, no rotation, centres aligned when unknown
  bool translation_known = false;  ///< false: the translation criterion is not applied
};

/// The paper's match criteria (its section 4.2), on the residual similarity after the prior.
struct MatchCriteria {
  double max_scale_deviation = 0.15;  ///< |s_residual - 1| at most this
  double max_rotation_deg = 10.0;     ///< |theta_residual| under this
  double max_translation_px =
      80.0;  ///< the query centre lands within this of the prior's (full-res px of the reference)
  int min_inliers = 6;
  /// With scale hypotheses (RegistrationOptions::scale_steps): judge |s_residual - 1| against the
  /// hypothesis the query was pre-scaled by, not against the prior's scale; the prior's scale is
  /// then taken as known only to within scale_step^scale_steps (a distance estimate 0.15 m off at
  /// 0.5 m is 25 % of scale). false: the paper's, against the prior.
  bool scale_about_hypothesis = false;
};

struct MsacOptions {
  int iterations = 2000;
  double threshold_px = 3.0;  ///< inlier distance, in the resized images' pixels
  std::uint64_t seed = 1;     ///< deterministic sampling
  bool refine = true;         ///< least-squares similarity on the inliers afterwards
};

/// Table 3 of the paper.
struct SeqSlamOptions {
  int patch_norm_size = 11;         ///< P_size
  double patch_norm_min_std = 0.1;  ///< sigma_min (of intensities in [0, 1])
  double border_fraction = 0.1;     ///< b
  int patch_size = 41;              ///< s
  int trajectory_points = 6;        ///< q
  int trajectory_length = 100;      ///< z: horizontal and vertical extent of the diagonal
  int trajectory_step = 20;         ///< spacing of trajectory starts in u and v
  /// "ssd" (exact, by FFT correlation: the fast path) or "sad" (the paper's sum of absolute
  /// differences, by direct summation: slow, for comparison)
  std::string difference = "ssd";
  /// ssd: also match a trajectory whose contrast is reversed (score E - 2 |C|), as between
  /// visible and infrared images where some materials swap dark for bright.
  bool contrast_invariant = false;
  /// "intensity" (the paper), "gradient": the magnitude of the smoothed image gradient, which
  /// keeps edges where materials swap brightness between modalities, or "mind": the modality
  /// independent neighbourhood descriptor (mindDescriptor), 8 channels of local self-similarity
  /// that hold where intensities map non-monotonically (visible against thermal).
  std::string representation = "intensity";
  /// 0: the whole reference is searched (the paper); > 0: only within this many resized-image
  /// pixels of where the prior puts each trajectory (needs prior.translation_known).
  int search_radius_px = 0;
  int threads = 1;  ///< 0: all cores
};

struct FeatureOptions {
  int max_features = 2000;
  double ratio = 0.8;  ///< Lowe's ratio test
};

struct RegistrationOptions {
  std::string method = "seqslam";  ///< seqslam, sift, orb, akaze
  int max_dimension_px = 400;      ///< x_res, y_res: the larger (pre-scaled) image's largest side
  /// > 1: register again with the estimate so far as the prior (pre-warp), which removes the bias
  /// that a residual rotation or scale gives SeqSLAM's long trajectories (VIS-NIR: 2 passes 90 %,
  /// 3 passes 100 % of 30 pairs); 1: one pass (the paper).
  int passes = 3;
  /// The first pass also tries the prior's rotation offset by multiples of rotation_step_deg up
  /// to +- rotation_search_deg and keeps the one with the most inliers: SeqSLAM's 141 px
  /// trajectories tolerate about 2 degrees of residual rotation, the prior may be off by more.
  double rotation_search_deg = 4.0;
  double rotation_step_deg = 4.0;
  /// Likewise for the scale: the prior's scale times scale_step^k, |k| <= scale_steps. A distance
  /// estimate 0.1 m off at 0.5 m is 20 % of scale, which 41 px patches do not tolerate.
  int scale_steps = 0;
  double scale_step = 1.2;
  /// true: the other scale hypotheses are tried only when the prior's scale (with its rotation
  /// hypotheses) gives no accepted registration, nearest first (k = -1, +1, -2, ...), stopping at
  /// the first accepted: one registration still, its cost the paper's when the prior is good.
  /// false: all are tried and the one with the most inliers kept.
  bool scale_search_on_failure = false;
  /// > 0 and the prior's translation known: the reference is cropped to this many times the
  /// query's footprint around where the prior puts it (a close-up's small footprint in a wide view).
  double reference_crop_factor = 0;
  /// The query gets max_dimension_px and the reference the same ratio, unless the reference would
  /// then exceed this many times max_dimension_px (both shrink). 1: the paper's rule (the larger
  /// image gets max_dimension_px), which leaves a close-up query in a wide reference with few
  /// trajectories: the first registration of a servo from afar failed so.
  double max_reference_ratio = 2.5;
  SeqSlamOptions seqslam;
  FeatureOptions features;
  MsacOptions msac;
  MatchCriteria criteria;

  std::string problem() const;  ///< empty when usable, else what is wrong (naming the parameter)
};

enum class RegistrationStatus {
  kSuccess = 0,
  kTooFewCorrespondences = 1,
  kNoConsensus = 2,
  kCriteriaFailed = 3,
  kBadInput = 4,
};
const char* toString(RegistrationStatus status);

struct Registration {
  RegistrationStatus status = RegistrationStatus::kBadInput;
  std::string message;  ///< why, when not kSuccess; on success, how if not directly (view_chain.h)
  std::string method;
  Similarity query_to_reference;  ///< full-resolution pixels
  Similarity residual;            ///< prior^-1 o estimate: what the match criteria judge (scale ~1, rotation ~0)
  int correspondences = 0, inliers = 0;
  std::vector<Correspondence> inlier_matches;
  double seconds = 0;  ///< wall time of the registration

  bool ok() const { return status == RegistrationStatus::kSuccess; }
};

/// One registration method. Thread-compatible: one registrar per thread.
class Registrar {
 public:
  virtual ~Registrar() = default;
  /// query and reference: mono8, bgr8 or 16-bit grey (any size >= 32 x 32).
  virtual Registration registerImages(const cv::Mat& query, const cv::Mat& reference,
                                      const RegistrationPrior& prior = {}) const = 0;
  virtual std::string name() const = 0;
};

/// The part of a reference image of reference_size that a registration under this prior uses
/// (RegistrationOptions::reference_crop_factor): crop_factor times the query's footprint, square,
/// about where the prior puts the query's centre, clipped to the image; the whole image when
/// crop_factor is 0 or the prior's translation unknown; empty when under 32 px a side is left.
/// Each scale or rotation hypothesis gets its own crop, so that a caller holding the whole
/// reference need not guess what the hypotheses need.
cv::Rect registrationCrop(const RegistrationPrior& prior, cv::Size query_size, cv::Size reference_size,
                          double crop_factor);

/// The registrar for options.method; nullptr with *error set when the options are unusable.
std::unique_ptr<Registrar> makeRegistrar(const RegistrationOptions& options, std::string* error = nullptr);

}  // namespace planetary_perception::toolpoint
