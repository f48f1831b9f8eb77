#include "planetary_perception/toolpoint_servoing/msac.h"

#include <complex>
#include <limits>
#include <random>

namespace planetary_perception::toolpoint {

namespace {

using Complex = std::complex<double>;

Complex toComplex(const cv::Point2f& p) { return {p.x, p.y}; }

// With pixels as complex numbers a similarity is z' = a z + b (a = s e^{i theta}).
Similarity fromComplex(Complex a, Complex b) { return {std::abs(a), std::arg(a), b.real(), b.imag()}; }

}  // namespace

Similarity fitSimilarity(const std::vector<Correspondence>& c, const std::vector<int>& indices) {
  Complex mq = 0, mr = 0;
  for (int i : indices) {
    mq += toComplex(c[i].query);
    mr += toComplex(c[i].reference);
  }
  mq /= static_cast<double>(indices.size());
  mr /= static_cast<double>(indices.size());
  Complex num = 0;
  double den = 0;
  for (int i : indices) {
    const Complex q = toComplex(c[i].query) - mq;
    num += (toComplex(c[i].reference) - mr) * std::conj(q);
    den += std::norm(q);
  }
  const Complex a = den > 0 ? num / den : Complex(1, 0);
  return fromComplex(a, mr - a * mq);
}

Result<MsacResult> estimateSimilarityMsac(const std::vector<Correspondence>& c, const MsacOptions& options) {
  const int n = static_cast<int>(c.size());
  if (n < 2) return Result<MsacResult>::failure("MSAC needs at least 2 correspondences, got " + std::to_string(n));
  const double t2 = options.threshold_px * options.threshold_px;
  auto cost = [&](const Similarity& m, std::vector<int>* inliers) {
    double sum = 0;
    for (int i = 0; i < n; ++i) {
      const cv::Point2d d = m.apply(c[i].query) - cv::Point2d(c[i].reference);
      const double e2 = d.dot(d);
      sum += std::min(e2, t2);
      if (inliers && e2 < t2) inliers->push_back(i);
    }
    return sum;
  };
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  Similarity best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int it = 0; it < options.iterations; ++it) {
    const int i = pick(rng);
    int j = pick(rng);
    if (i == j) continue;
    const Complex dq = toComplex(c[j].query) - toComplex(c[i].query);
    if (std::norm(dq) < 1.0) continue;  // too close to fix scale and rotation
    const Complex a = (toComplex(c[j].reference) - toComplex(c[i].reference)) / dq;
    const Similarity m = fromComplex(a, toComplex(c[i].reference) - a * toComplex(c[i].query));
    const double e = cost(m, nullptr);
    if (e < best_cost) {
      best_cost = e;
      best = m;
    }
  }
  MsacResult out;
  cost(best, &out.inliers);
  if (out.inliers.size() < 2)
    return Result<MsacResult>::failure("MSAC found no similarity with two inliers among " + std::to_string(n) +
                                       " correspondences");
  out.model = best;
  if (options.refine) {
    // Least squares on the inliers, then once more on the inliers of the refined model.
    for (int pass = 0; pass < 2; ++pass) {
      const Similarity refined = fitSimilarity(c, out.inliers);
      std::vector<int> inliers;
      cost(refined, &inliers);
      if (inliers.size() < out.inliers.size()) break;
      out.model = refined;
      out.inliers = std::move(inliers);
    }
  }
  return Result<MsacResult>::success(std::move(out));
}

}  // namespace planetary_perception::toolpoint
