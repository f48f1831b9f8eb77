// Registration of each toolpoint view through the one before it. Under another sun than the
// context image's, the direct registration of a close-up onto the context matches shading that has
// turned: with few inliers it can land a scale step off or fail, and the servo stops at the wrong
// place or halts. The previous accepted view was taken by the same camera under the same light a
// move ago, so the view registers onto it reliably; composed with the previous view's registration
// onto the context, that gives a current -> context estimate that does not depend on the light.
// It is the prior of the direct registration, which is kept when it agrees with it (so errors do
// not accumulate along the chain) and replaced by it when it disagrees or fails. The first view
// has no predecessor: its registration is the direct one alone.
//
// Not thread-safe: one chain per servo loop.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "planetary_perception/toolpoint_servoing/registration.h"

namespace planetary_perception::toolpoint {

struct ViewChainOptions {
  bool enabled = false;  ///< false: every registration is the direct one (the paper)
  /// A direct registration disagrees with the chained one, which is then used, when their scales
  /// differ by more than this fraction, their rotations by more than this many degrees, or they put
  /// the view's centre more than this many view pixels apart.
  double max_scale_disagreement = 0.05;
  double max_rotation_disagreement_deg = 3.0;
  double max_translation_disagreement_px = 30.0;
  /// Of a view onto the previous one: same camera, same light.
  RegistrationOptions registration;

  std::string problem() const;  ///< empty when usable, else what is wrong (naming the field)
};

class ViewChain {
 public:
  /// nullptr with *error set when the options are unusable.
  static std::unique_ptr<ViewChain> make(const ViewChainOptions& options, std::string* error = nullptr);

  /// Forgets the previous view (a new goal).
  void reset();

  /// Registers `view` onto the context image: `direct(prior)` registers it onto the context under a
  /// prior. With the chain enabled and a previous view, the view is first registered onto that
  /// view, and the composed estimate becomes the direct registration's prior; the result is the
  /// direct registration unless it failed or disagrees (the options), then the chained one, its
  /// message saying why. An accepted result makes `view` the previous view.
  Registration registerView(const cv::Mat& view, const RegistrationPrior& prior,
                            const std::function<Registration(const RegistrationPrior&)>& direct);

  /// Makes `view` the previous view with view_to_context as its registration onto the context,
  /// but only to measure the next view against (lastLink()) and to give the direct registration
  /// its prior: an unverified view_to_context (ServoStep::probe's prior) never replaces the direct
  /// registration.
  void measureFrom(const cv::Mat& view, const Similarity& view_to_context);

  /// The last view's registration onto its predecessor (status kBadInput when none was tried).
  const Registration& lastChained() const { return chained_; }
  /// The last view -> its predecessor, when that registration succeeded (its scale measures the
  /// distance with the move between them: ServoOptions::distance_from_motion).
  const std::optional<Similarity>& lastLink() const { return link_; }

 private:
  ViewChain(ViewChainOptions options, std::unique_ptr<Registrar> registrar);

  ViewChainOptions options_;
  std::unique_ptr<Registrar> registrar_;
  cv::Mat previous_;
  Similarity previous_to_context_;
  bool previous_verified_ = false;  // previous_to_context_ is a registration (not measureFrom's prior)
  Registration chained_;
  std::optional<Similarity> link_;
};

}  // namespace planetary_perception::toolpoint
