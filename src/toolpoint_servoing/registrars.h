// Internal: the pre-processing every method shares and the factories of the methods.
#pragma once

#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "planetary_perception/toolpoint_servoing/registration.h"

namespace planetary_perception::toolpoint::detail {

/// The images a method works on: greyscale CV_32F in [0, 1]; the reference (cropped when asked)
/// brought to the query's scale and orientation by the prior's inverse; the larger of the two at
/// max_dimension_px. The query keeps its axes so that its trajectories can use all of it.
struct Prepared {
  cv::Mat query, reference;
  Similarity query_to_working;  ///< full-resolution query -> working query pixels
  Similarity reference_to_working;
  Similarity predicted;  ///< working query -> working reference, as the prior expects
};

/// Proposes correspondences in working pixels; MSAC and the criteria are shared.
class CorrespondenceRegistrar : public Registrar {
 public:
  explicit CorrespondenceRegistrar(RegistrationOptions options) : options_(std::move(options)) {}
  Registration registerImages(const cv::Mat& query, const cv::Mat& reference,
                              const RegistrationPrior& prior) const override;
  std::string name() const override { return options_.method; }

 protected:
  virtual std::vector<Correspondence> correspond(const Prepared& images, bool translation_known) const = 0;
  /// One pass on grey CV_32F images: pre-warped by `working`, judged against the caller's `prior`.
  Registration registerOnce(const cv::Mat& query, const cv::Mat& reference, const RegistrationPrior& working,
                            const RegistrationPrior& prior) const;
  RegistrationOptions options_;
};

std::unique_ptr<Registrar> makeSeqSlamRegistrar(const RegistrationOptions& options);
std::unique_ptr<Registrar> makeFeatureRegistrar(const RegistrationOptions& options);

}  // namespace planetary_perception::toolpoint::detail
