#include "planetary_perception/toolpoint_servoing/view_chain.h"

#include <cmath>
#include <cstdio>

namespace planetary_perception::toolpoint {

std::string ViewChainOptions::problem() const {
  if (!(max_scale_disagreement > 0)) return "max_scale_disagreement must be positive";
  if (!(max_rotation_disagreement_deg > 0)) return "max_rotation_disagreement_deg must be positive";
  if (!(max_translation_disagreement_px > 0)) return "max_translation_disagreement_px must be positive";
  if (const std::string why = registration.problem(); !why.empty()) return "registration: " + why;
  return "";
}

std::unique_ptr<ViewChain> ViewChain::make(const ViewChainOptions& options, std::string* error) {
  if (const std::string why = options.problem(); !why.empty()) {
    if (error) *error = why;
    return nullptr;
  }
  auto registrar = makeRegistrar(options.registration, error);
  if (!registrar) return nullptr;
  return std::unique_ptr<ViewChain>(new ViewChain(options, std::move(registrar)));
}

ViewChain::ViewChain(ViewChainOptions options, std::unique_ptr<Registrar> registrar)
    : options_(std::move(options)), registrar_(std::move(registrar)) {}

void ViewChain::reset() {
  previous_.release();
  chained_ = Registration{};
  link_.reset();
}

void ViewChain::measureFrom(const cv::Mat& view, const Similarity& view_to_context) {
  previous_ = view.clone();
  previous_to_context_ = view_to_context;
  previous_verified_ = false;
}

Registration ViewChain::registerView(const cv::Mat& view, const RegistrationPrior& prior,
                                     const std::function<Registration(const RegistrationPrior&)>& direct) {
  chained_ = Registration{};
  link_.reset();
  RegistrationPrior direct_prior = prior;
  if (options_.enabled && !previous_.empty() && prior.translation_known) {
    // Where the prior (the motion since the previous view) puts this view in the previous one.
    const Similarity to_previous = previous_to_context_.inverse().compose(prior.query_to_reference);
    chained_ = registrar_->registerImages(view, previous_, RegistrationPrior{to_previous, true});
    if (chained_.ok()) {
      link_ = chained_.query_to_reference;
      chained_.query_to_reference = previous_to_context_.compose(chained_.query_to_reference);
      chained_.residual = prior.query_to_reference.inverse().compose(chained_.query_to_reference);
      for (Correspondence& c : chained_.inlier_matches)
        c.reference = cv::Point2f(previous_to_context_.apply(c.reference));
      direct_prior.query_to_reference = chained_.query_to_reference;
    }
  }
  Registration out = direct(direct_prior);
  if (chained_.ok() && previous_verified_) {
    char why[200] = "";
    if (!out.ok()) {
      std::snprintf(why, sizeof why, "through the previous view; the direct registration failed (%s: %s)",
                    toString(out.status), out.message.c_str());
    } else {
      // Both onto the context: compare them at the view's centre, in view pixels.
      const Similarity& d = out.query_to_reference;
      const Similarity& c = chained_.query_to_reference;
      const cv::Point2d centre(0.5 * (view.cols - 1), 0.5 * (view.rows - 1));
      const cv::Point2d shift = d.apply(centre) - c.apply(centre);
      const double scale = d.scale / c.scale - 1;
      const double rotation_deg = std::remainder(d.rotation_rad - c.rotation_rad, 2 * M_PI) * 180 / M_PI;
      const double translation_px = std::hypot(shift.x, shift.y) / c.scale;
      if (std::abs(scale) > options_.max_scale_disagreement ||
          std::abs(rotation_deg) > options_.max_rotation_disagreement_deg ||
          translation_px > options_.max_translation_disagreement_px)
        std::snprintf(why, sizeof why,
                      "through the previous view; the direct registration disagreed by scale %+.1f %%, rotation "
                      "%+.1f deg, %.0f px",
                      100 * scale, rotation_deg, translation_px);
    }
    if (why[0] != '\0') {
      const double seconds = out.seconds + chained_.seconds;
      out = chained_;
      out.message = why;
      out.seconds = seconds;
    } else {
      out.seconds += chained_.seconds;
    }
  }
  if (out.ok() && options_.enabled) {
    previous_ = view.clone();
    previous_to_context_ = out.query_to_reference;
    previous_verified_ = true;
  }
  return out;
}

}  // namespace planetary_perception::toolpoint
