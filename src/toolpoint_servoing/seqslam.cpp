#include "planetary_perception/toolpoint_servoing/seqslam.h"

#include <algorithm>
#include <limits>
#include <map>
#include <memory>
#include <mutex>

#include <fftw3.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "registrars.h"

namespace planetary_perception::toolpoint {

cv::Mat patchNormalise(const cv::Mat& image, int size, double min_std, const cv::Mat& valid) {
  CV_Assert(image.type() == CV_32F);
  cv::Mat mean, mean_sq;
  cv::boxFilter(image, mean, CV_32F, cv::Size(size, size), cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  cv::boxFilter(image.mul(image), mean_sq, CV_32F, cv::Size(size, size), cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  cv::Mat var = mean_sq - mean.mul(mean), sd;
  cv::max(var, 0.0, var);
  cv::sqrt(var, sd);
  cv::max(sd, min_std, sd);
  cv::Mat out = (image - mean) / sd;
  if (!valid.empty()) out.setTo(0.0f, valid == 0);
  return out;
}

cv::Mat mindDescriptor(const cv::Mat& image) {
  CV_Assert(image.type() == CV_32F);
  constexpr int kShifts[8][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, -1}, {1, -1}, {-1, 1}};
  cv::Mat padded;
  cv::copyMakeBorder(image, padded, 1, 1, 1, 1, cv::BORDER_REFLECT);
  std::vector<cv::Mat> d(8);
  cv::Mat mean = cv::Mat::zeros(image.size(), CV_32F);
  for (int i = 0; i < 8; ++i) {
    const cv::Mat shifted = padded(cv::Rect(1 + kShifts[i][0], 1 + kShifts[i][1], image.cols, image.rows));
    cv::Mat diff = image - shifted;
    cv::GaussianBlur(diff.mul(diff), d[i], cv::Size(0, 0), 1.0, 0, cv::BORDER_REFLECT);
    mean += d[i];
  }
  mean /= 8;
  // A flat patch has V = 0: a floor of a thousandth of the image's mean keeps it finite.
  cv::max(mean, 1e-3 * cv::mean(mean)[0] + 1e-9, mean);
  cv::Mat largest(image.size(), CV_32F, cv::Scalar(0));
  for (cv::Mat& di : d) {
    cv::divide(di, mean, di, -1.0);
    cv::exp(di, di);
    cv::max(largest, di, largest);
  }
  for (cv::Mat& di : d) cv::divide(di, largest, di);
  cv::Mat out;
  cv::merge(d, out);
  return out;
}

namespace {

// A complex buffer FFTW allocated (aligned as its plans expect), seen by OpenCV as CV_32FC2.
class FftBuffer {
 public:
  explicit FftBuffer(cv::Size size)
      : data_(static_cast<fftwf_complex*>(fftwf_malloc(sizeof(fftwf_complex) * size.area())), fftwf_free),
        mat_(size, CV_32FC2, data_.get()) {
    if (!data_) throw std::bad_alloc();
  }
  cv::Mat& mat() { return mat_; }
  fftwf_complex* data() { return data_.get(); }

 private:
  std::unique_ptr<fftwf_complex, void (*)(void*)> data_;
  cv::Mat mat_;
};

// Out-of-place 2-D complex FFTs of one size (FFTW's estimated in-place plans are 1.6 times slower
// here). Plans are made once per size under a lock (FFTW's planner is not thread-safe); executing
// a plan on other buffers of the same alignment is.
class Fft {
 public:
  static const Fft& of(cv::Size size) {
    static std::mutex mutex;
    static std::map<std::pair<int, int>, std::unique_ptr<Fft>> plans;
    const std::lock_guard<std::mutex> lock(mutex);
    auto& plan = plans[{size.width, size.height}];
    if (!plan) plan.reset(new Fft(size));
    return *plan;
  }
  Fft(const Fft&) = delete;
  Fft& operator=(const Fft&) = delete;
  ~Fft() {
    fftwf_destroy_plan(forward_);
    fftwf_destroy_plan(inverse_);
  }
  void forward(FftBuffer& in, FftBuffer& out) const { fftwf_execute_dft(forward_, in.data(), out.data()); }
  /// Unnormalised: the result is N times the inverse.
  void inverse(FftBuffer& in, FftBuffer& out) const { fftwf_execute_dft(inverse_, in.data(), out.data()); }

 private:
  explicit Fft(cv::Size size) {
    FftBuffer a(size), b(size);
    forward_ = fftwf_plan_dft_2d(size.height, size.width, a.data(), b.data(), FFTW_FORWARD, FFTW_ESTIMATE);
    inverse_ = fftwf_plan_dft_2d(size.height, size.width, a.data(), b.data(), FFTW_BACKWARD, FFTW_ESTIMATE);
  }
  fftwf_plan forward_, inverse_;
};

constexpr int kMaxChannels = 8;

// Buffers kept per thread between registrations: a servo registers image after image of one
// size, and fresh megabyte buffers each time cost page faults that showed up as 15 % of the time.
// Slots: 0 input, 1 template, 2 its spectrum, 3 the summed product, 4 + c the reference's channel c.
FftBuffer& scratch(int slot, cv::Size size) {
  thread_local std::unique_ptr<FftBuffer> buffers[4 + kMaxChannels];
  auto& b = buffers[slot];
  if (!b || b->mat().size() != size) b = std::make_unique<FftBuffer>(size);
  return *b;
}

struct Trajectory {
  cv::Point start;  ///< centre of the first patch in the query
};

// Geometry shared by the SSD and SAD paths.
struct Layout {
  int s, half, q, d, span;  // patch size, its half, points, spacing, template side (s + z)
  std::vector<Trajectory> trajectories;
  cv::Size positions;  // template top-left positions that fit the reference
};

Layout layout(const cv::Mat& query, const cv::Mat& reference, const SeqSlamOptions& o, const cv::Mat& valid) {
  Layout l;
  l.s = o.patch_size;
  l.half = o.patch_size / 2;
  l.q = o.trajectory_points;
  l.d = l.q > 1 ? o.trajectory_length / (l.q - 1) : 0;
  l.span = l.s + o.trajectory_length;
  l.positions = cv::Size(reference.cols - l.span + 1, reference.rows - l.span + 1);
  const int bx = static_cast<int>(std::lround(o.border_fraction * query.cols));
  const int by = static_cast<int>(std::lround(o.border_fraction * query.rows));
  for (int v = by + l.half; v + o.trajectory_length + l.half <= query.rows - 1 - by; v += o.trajectory_step)
    for (int u = bx + l.half; u + o.trajectory_length + l.half <= query.cols - 1 - bx; u += o.trajectory_step) {
      const cv::Rect box(u - l.half, v - l.half, l.span, l.span);
      // Every patch on the diagonal must lie where the query has pixels.
      bool inside = true;
      for (int k = 0; k < l.q && inside && !valid.empty(); ++k) {
        const cv::Rect patch(u - l.half + k * l.d, v - l.half + k * l.d, l.s, l.s);
        inside = cv::countNonZero(valid(patch)) == patch.area();
      }
      if (inside && (box & cv::Rect(0, 0, query.cols, query.rows)) == box) l.trajectories.push_back({{u, v}});
    }
  return l;
}

// The window of template positions to search for a trajectory.
cv::Rect searchWindow(const Layout& l, const Trajectory& t, const SeqSlamOptions& o, const Similarity* predicted) {
  const cv::Rect all(0, 0, l.positions.width, l.positions.height);
  if (o.search_radius_px <= 0 || predicted == nullptr) return all;
  const cv::Point2d p = predicted->apply(cv::Point2d(t.start)) - cv::Point2d(l.half, l.half);
  const int r = o.search_radius_px;
  return cv::Rect(static_cast<int>(std::lround(p.x)) - r, static_cast<int>(std::lround(p.y)) - r, 2 * r + 1,
                  2 * r + 1) &
         all;
}

// The minimum of a score map inside a window, refined by a parabola through its neighbours.
bool minimum(const cv::Mat& score, const cv::Rect& window, cv::Point2f* at, float* value) {
  if (window.empty()) return false;
  double v;
  cv::Point p;
  cv::minMaxLoc(score(window), &v, nullptr, &p, nullptr);
  p += window.tl();
  auto offset = [](float a, float b, float c) {
    const float den = a - 2 * b + c;
    return den > 0 ? std::clamp(0.5f * (a - c) / den, -0.5f, 0.5f) : 0.0f;
  };
  float dx = 0, dy = 0;
  if (p.x > 0 && p.x + 1 < score.cols)
    dx = offset(score.at<float>(p.y, p.x - 1), score.at<float>(p.y, p.x), score.at<float>(p.y, p.x + 1));
  if (p.y > 0 && p.y + 1 < score.rows)
    dy = offset(score.at<float>(p.y - 1, p.x), score.at<float>(p.y, p.x), score.at<float>(p.y + 1, p.x));
  *at = cv::Point2f(p.x + dx, p.y + dy);
  *value = static_cast<float>(v);
  return true;
}

std::vector<Correspondence> ssd(const cv::Mat& Q_in, const cv::Mat& R_in, const Layout& l, const SeqSlamOptions& o,
                                const Similarity* predicted) {
  const int n = static_cast<int>(l.trajectories.size());
  std::vector<Correspondence> found(n);
  std::vector<char> ok(n, 0);
  // Channels add: the squared differences summed over them, each correlated on its own and the
  // products summed before one inverse transform.
  const auto planes = [](const cv::Mat& m) {
    std::vector<cv::Mat> out{m};  // one channel: no copy
    if (m.channels() > 1) cv::split(m, out);
    return out;
  };
  const std::vector<cv::Mat> Q = planes(Q_in), R = planes(R_in);
  const int channels = static_cast<int>(R.size());
  CV_Assert(channels == static_cast<int>(Q.size()) && channels <= kMaxChannels);
  // E(x) = sum_c sum_k box_s(R_c^2)(x + o_k): the reference's energy under the q patches, for all trajectories.
  // Kept per thread; the workers below see it through this (non-thread_local) reference.
  thread_local cv::Mat squared, integral, energy_buffer;
  cv::Mat& energy = energy_buffer;
  cv::multiply(R[0], R[0], squared);
  for (int c = 1; c < channels; ++c) cv::accumulateSquare(R[c], squared);
  cv::integral(squared, integral, CV_64F);
  energy.create(l.positions, CV_32F);
  for (int y = 0; y < l.positions.height; ++y)
    for (int x = 0; x < l.positions.width; ++x) {
      double e = 0;
      for (int k = 0; k < l.q; ++k) {
        const int x0 = x + k * l.d, y0 = y + k * l.d;
        e += integral.at<double>(y0 + l.s, x0 + l.s) - integral.at<double>(y0, x0 + l.s) -
             integral.at<double>(y0 + l.s, x0) + integral.at<double>(y0, x0);
      }
      energy.at<float>(y, x) = static_cast<float>(e);
    }
  // The reference's spectra, once; cyclic correlation is exact at every position that fits.
  const cv::Size N(cv::getOptimalDFTSize(R_in.cols), cv::getOptimalDFTSize(R_in.rows));
  const Fft& fft = Fft::of(N);
  std::vector<FftBuffer*> spectra;
  FftBuffer& input = scratch(0, N);
  for (int c = 0; c < channels; ++c) {
    input.mat().setTo(cv::Scalar::all(0));
    for (int y = 0; y < R_in.rows; ++y) {
      const float* src = R[c].ptr<float>(y);
      cv::Vec2f* dst = input.mat().ptr<cv::Vec2f>(y);
      for (int x = 0; x < R_in.cols; ++x) dst[x][0] = src[x];
    }
    spectra.push_back(&scratch(4 + c, N));
    fft.forward(input, *spectra.back());
  }
  const float inverse_n = 1.0f / static_cast<float>(N.area());

  // Two trajectories per complex FFT pair: the real and imaginary parts of one template.
  const int pairs = (n + 1) / 2;
  auto work = [&](const cv::Range& range) {
    FftBuffer &templ = scratch(1, N), &transformed = scratch(2, N), &product = scratch(3, N);
    for (int pair = range.start; pair < range.end; ++pair) {
      double templ_energy[2] = {0, 0};
      for (int c = 0; c < channels; ++c) {
        templ.mat().setTo(cv::Scalar::all(0));
        for (int part = 0; part < 2; ++part) {
          const int t = 2 * pair + part;
          if (t >= n) break;
          const cv::Point start = l.trajectories[t].start;
          for (int k = 0; k < l.q; ++k) {
            const cv::Mat patch = Q[c](cv::Rect(start.x - l.half + k * l.d, start.y - l.half + k * l.d, l.s, l.s));
            templ_energy[part] += patch.dot(patch);
            for (int y = 0; y < l.s; ++y) {
              const float* src = patch.ptr<float>(y);
              cv::Vec2f* dst = templ.mat().ptr<cv::Vec2f>(y + k * l.d) + k * l.d;
              for (int x = 0; x < l.s; ++x) dst[x][part] += src[x];
            }
          }
        }
        fft.forward(templ, transformed);
        // product (+)= spectrum * conj(transformed), a loop the compiler vectorises.
        const float* a = reinterpret_cast<const float*>(spectra[c]->data());
        const float* b = reinterpret_cast<const float*>(transformed.data());
        float* p = reinterpret_cast<float*>(product.data());
        if (c == 0)
          for (int i = 0, end = 2 * N.area(); i < end; i += 2) {
            p[i] = a[i] * b[i] + a[i + 1] * b[i + 1];
            p[i + 1] = a[i + 1] * b[i] - a[i] * b[i + 1];
          }
        else
          for (int i = 0, end = 2 * N.area(); i < end; i += 2) {
            p[i] += a[i] * b[i] + a[i + 1] * b[i + 1];
            p[i + 1] += a[i + 1] * b[i] - a[i] * b[i + 1];
          }
      }
      fft.inverse(product, templ);
      for (int part = 0; part < 2; ++part) {
        const int t = 2 * pair + part;
        if (t >= n) break;
        // templ = N (C_a - i C_b), from the conjugated template: score = E - 2 C + |G|^2, fused
        // with the search for its minimum (no score map is stored).
        const float gain = (part == 0 ? -2.0f : 2.0f) * inverse_n;
        const float offset = static_cast<float>(templ_energy[part]);
        const bool absolute = o.contrast_invariant;
        auto score = [&](int x, int y) {
          const float c = templ.mat().ptr<cv::Vec2f>(y)[x][part];
          return energy.ptr<float>(y)[x] + (absolute ? -2.0f * inverse_n * std::abs(c) : gain * c) + offset;
        };
        const cv::Rect window = searchWindow(l, l.trajectories[t], o, predicted);
        if (window.empty()) continue;
        float best = std::numeric_limits<float>::infinity();
        cv::Point at;
        for (int y = window.y; y < window.y + window.height; ++y) {
          const cv::Vec2f* c = templ.mat().ptr<cv::Vec2f>(y);
          const float* e = energy.ptr<float>(y);
          for (int x = window.x; x < window.x + window.width; ++x) {
            const float v = e[x] + (absolute ? -2.0f * inverse_n * std::abs(c[x][part]) : gain * c[x][part]);
            if (v < best) {
              best = v;
              at = {x, y};
            }
          }
        }
        // Sub-pixel: a parabola through the minimum and its neighbours in each direction.
        auto offsetOf = [](float a, float b, float c) {
          const float den = a - 2 * b + c;
          return den > 0 ? std::clamp(0.5f * (a - c) / den, -0.5f, 0.5f) : 0.0f;
        };
        const float b = best + offset;
        const float dx =
            at.x > 0 && at.x + 1 < l.positions.width ? offsetOf(score(at.x - 1, at.y), b, score(at.x + 1, at.y)) : 0.0f;
        const float dy = at.y > 0 && at.y + 1 < l.positions.height
                             ? offsetOf(score(at.x, at.y - 1), b, score(at.x, at.y + 1))
                             : 0.0f;
        found[t] = {cv::Point2f(l.trajectories[t].start), cv::Point2f(at.x + dx + l.half, at.y + dy + l.half),
                    b / static_cast<float>(l.q * l.s * l.s * channels)};
        ok[t] = 1;
      }
    }
  };
  if (o.threads == 1)
    work(cv::Range(0, pairs));
  else
    cv::parallel_for_(cv::Range(0, pairs), work, o.threads > 0 ? o.threads : -1);
  std::vector<Correspondence> out;
  for (int t = 0; t < n; ++t)
    if (ok[t]) out.push_back(found[t]);
  return out;
}

// The paper's sum of absolute differences, by direct summation; each patch's map is computed once
// and shared by the trajectories that pass through it.
std::vector<Correspondence> sad(const cv::Mat& Q, const cv::Mat& R, const Layout& l, const SeqSlamOptions& o,
                                const Similarity* predicted) {
  const cv::Size maps(R.cols - l.s + 1, R.rows - l.s + 1);
  std::map<std::pair<int, int>, cv::Mat> cache;
  auto differenceMap = [&](cv::Point centre) -> const cv::Mat& {
    cv::Mat& map = cache[{centre.x, centre.y}];
    if (!map.empty()) return map;
    map.create(maps, CV_32F);
    const cv::Mat patch = Q(cv::Rect(centre.x - l.half, centre.y - l.half, l.s, l.s));
    cv::parallel_for_(
        cv::Range(0, maps.height),
        [&](const cv::Range& rows) {
          for (int y = rows.start; y < rows.end; ++y)
            for (int x = 0; x < maps.width; ++x)
              map.at<float>(y, x) = static_cast<float>(cv::norm(R(cv::Rect(x, y, l.s, l.s)), patch, cv::NORM_L1));
        },
        o.threads > 0 ? o.threads : -1);
    return map;
  };
  std::vector<Correspondence> out;
  for (const Trajectory& t : l.trajectories) {
    cv::Mat score = cv::Mat::zeros(l.positions, CV_32F);
    for (int k = 0; k < l.q; ++k)
      score += differenceMap(t.start + cv::Point(k * l.d, k * l.d))(
          cv::Rect(k * l.d, k * l.d, l.positions.width, l.positions.height));
    cv::Point2f at;
    float value;
    if (minimum(score, searchWindow(l, t, o, predicted), &at, &value))
      out.push_back({cv::Point2f(t.start), at + cv::Point2f(l.half, l.half), value / (l.q * l.s * l.s)});
  }
  return out;
}

}  // namespace

std::vector<Correspondence> seqslamCorrespondences(const cv::Mat& query, const cv::Mat& reference,
                                                   const SeqSlamOptions& options, const cv::Mat& query_valid,
                                                   const Similarity* predicted) {
  const Layout l = layout(query, reference, options, query_valid);
  if (l.trajectories.empty() || l.positions.width < 1 || l.positions.height < 1) return {};
  return options.difference == "sad" ? sad(query, reference, l, options, predicted)
                                     : ssd(query, reference, l, options, predicted);
}

namespace detail {
namespace {

// The image SeqSLAM compares: patch-normalised intensity or gradient magnitude, or MIND (already
// normalised per pixel).
cv::Mat represent(const cv::Mat& image, const SeqSlamOptions& o) {
  if (o.representation == "mind") return mindDescriptor(image);
  if (o.representation != "gradient") return patchNormalise(image, o.patch_norm_size, o.patch_norm_min_std);
  cv::Mat smooth, gx, gy, magnitude;
  cv::GaussianBlur(image, smooth, cv::Size(0, 0), 1.5);
  cv::Sobel(smooth, gx, CV_32F, 1, 0);
  cv::Sobel(smooth, gy, CV_32F, 0, 1);
  cv::magnitude(gx, gy, magnitude);
  return patchNormalise(magnitude, o.patch_norm_size, o.patch_norm_min_std);
}

class SeqSlamRegistrar : public CorrespondenceRegistrar {
 public:
  using CorrespondenceRegistrar::CorrespondenceRegistrar;

 protected:
  std::vector<Correspondence> correspond(const Prepared& images, bool translation_known) const override {
    const SeqSlamOptions& o = options_.seqslam;
    return seqslamCorrespondences(represent(images.query, o), represent(images.reference, o), o, cv::Mat(),
                                  translation_known ? &images.predicted : nullptr);
  }
};

}  // namespace

std::unique_ptr<Registrar> makeSeqSlamRegistrar(const RegistrationOptions& options) {
  return std::make_unique<SeqSlamRegistrar>(options);
}

}  // namespace detail
}  // namespace planetary_perception::toolpoint
