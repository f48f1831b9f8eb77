// Feature baselines (the paper's SURF comparison; SURF is not in Debian's OpenCV): SIFT, ORB or
// AKAZE keypoints on the pre-processed images, matched with Lowe's ratio test, then the shared
// MSAC and criteria.
#include <opencv2/features2d.hpp>

#include "registrars.h"

namespace planetary_perception::toolpoint::detail {
namespace {

class FeatureRegistrar : public CorrespondenceRegistrar {
 public:
  explicit FeatureRegistrar(const RegistrationOptions& options) : CorrespondenceRegistrar(options) {
    const int n = options.features.max_features;
    if (options.method == "sift")
      detector_ = cv::SIFT::create(n);
    else if (options.method == "orb")
      detector_ = cv::ORB::create(n);
    else
      detector_ = cv::AKAZE::create();
    norm_ = options.method == "sift" ? cv::NORM_L2 : cv::NORM_HAMMING;
  }

 protected:
  std::vector<Correspondence> correspond(const Prepared& images, bool) const override {
    std::vector<cv::KeyPoint> kq, kr;
    cv::Mat dq, dr, q8, r8;
    images.query.convertTo(q8, CV_8U, 255);
    images.reference.convertTo(r8, CV_8U, 255);
    detector_->detectAndCompute(q8, cv::noArray(), kq, dq);
    detector_->detectAndCompute(r8, cv::noArray(), kr, dr);
    std::vector<Correspondence> out;
    if (kq.size() < 2 || kr.size() < 2) return out;
    std::vector<std::vector<cv::DMatch>> knn;
    cv::BFMatcher(norm_).knnMatch(dq, dr, knn, 2);
    for (const auto& m : knn)
      if (m.size() == 2 && m[0].distance < options_.features.ratio * m[1].distance)
        out.push_back({kq[m[0].queryIdx].pt, kr[m[0].trainIdx].pt, m[0].distance});
    return out;
  }

 private:
  cv::Ptr<cv::Feature2D> detector_;
  int norm_;
};

}  // namespace

std::unique_ptr<Registrar> makeFeatureRegistrar(const RegistrationOptions& options) {
  return std::make_unique<FeatureRegistrar>(options);
}

}  // namespace planetary_perception::toolpoint::detail
