#include "planetary_perception/world/noise.h"

#include <algorithm>

namespace planetary_perception::world {

namespace {

inline double fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }
inline double dfade(double t) { return 30 * t * t * (t * (t - 2) + 1); }

}  // namespace

double valueNoise3(const Eigen::Vector3d& p, std::uint64_t seed, Eigen::Vector3d* grad) {
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy), iz = static_cast<std::int64_t>(fz);
  const double tx = p.x() - fx, ty = p.y() - fy, tz = p.z() - fz;
  const double u = fade(tx), v = fade(ty), w = fade(tz);
  double c[2][2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int d = 0; d < 2; ++d) c[a][b][d] = hash01(ix + a, iy + b, iz + d, seed) * 2.0 - 1.0;
  // Trilinear in the faded coordinates.
  const double x00 = c[0][0][0] + u * (c[1][0][0] - c[0][0][0]);
  const double x10 = c[0][1][0] + u * (c[1][1][0] - c[0][1][0]);
  const double x01 = c[0][0][1] + u * (c[1][0][1] - c[0][0][1]);
  const double x11 = c[0][1][1] + u * (c[1][1][1] - c[0][1][1]);
  const double y0 = x00 + v * (x10 - x00), y1 = x01 + v * (x11 - x01);
  const double value = y0 + w * (y1 - y0);
  if (grad) {
    const double dx00 = c[1][0][0] - c[0][0][0], dx10 = c[1][1][0] - c[0][1][0];
    const double dx01 = c[1][0][1] - c[0][0][1], dx11 = c[1][1][1] - c[0][1][1];
    const double dy0 = dx00 + v * (dx10 - dx00), dy1 = dx01 + v * (dx11 - dx01);
    const double gx = (dy0 + w * (dy1 - dy0)) * dfade(tx);
    const double gy = ((x10 - x00) + w * ((x11 - x01) - (x10 - x00))) * dfade(ty);
    const double gz = (y1 - y0) * dfade(tz);
    *grad = Eigen::Vector3d(gx, gy, gz);
  }
  return value;
}

double valueNoise2(double x, double y, std::uint64_t seed, Eigen::Vector2d* grad) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double tx = x - fx, ty = y - fy, u = fade(tx), v = fade(ty);
  const double c00 = hash01(ix, iy, 0, seed) * 2 - 1, c10 = hash01(ix + 1, iy, 0, seed) * 2 - 1;
  const double c01 = hash01(ix, iy + 1, 0, seed) * 2 - 1, c11 = hash01(ix + 1, iy + 1, 0, seed) * 2 - 1;
  const double a = c00 + u * (c10 - c00), b = c01 + u * (c11 - c01);
  if (grad) {
    const double gx = ((c10 - c00) + v * ((c11 - c01) - (c10 - c00))) * dfade(tx);
    const double gy = (b - a) * dfade(ty);
    *grad = Eigen::Vector2d(gx, gy);
  }
  return a + v * (b - a);
}

namespace {

// Weight of an octave of the given wavelength: 1 above 2 * min, 0 below min, linear between.
inline double octaveWeight(double wavelength, double min_wavelength) {
  if (min_wavelength <= 0) return 1.0;
  return std::clamp(wavelength / min_wavelength - 1.0, 0.0, 1.0);
}

// The octave sum shared by the 2-D and 3-D fractals: noise(k, lambda, g) evaluates octave k at
// wavelength lambda, writing its gradient to g when g is non-null.
template <typename Grad, typename Noise>
double fractalSum(const Fbm& f, double min_wavelength, Grad* grad, Noise&& noise) {
  double sum = 0, norm = 0, amplitude = 1, lambda = f.wavelength;
  if (grad) grad->setZero();
  for (int k = 0; k < f.octaves; ++k) {
    const double weight = octaveWeight(lambda, min_wavelength);
    norm += amplitude;
    if (weight > 0) {
      Grad g;
      sum += weight * amplitude * noise(k, lambda, grad ? &g : nullptr);
      if (grad) *grad += weight * amplitude / lambda * g;
    }
    amplitude *= f.gain;
    lambda /= f.lacunarity;
  }
  if (grad) *grad /= norm;
  return sum / norm;
}

}  // namespace

double Fbm::operator()(const Eigen::Vector3d& p, double min_wavelength, Eigen::Vector3d* grad) const {
  return fractalSum(*this, min_wavelength, grad, [&](int k, double lambda, Eigen::Vector3d* g) {
    return valueNoise3(p / lambda, seed + 7919 * k, g);
  });
}

double Fbm::operator()(double x, double y, double min_wavelength, Eigen::Vector2d* grad) const {
  return fractalSum(*this, min_wavelength, grad, [&](int k, double lambda, Eigen::Vector2d* g) {
    return valueNoise2(x / lambda, y / lambda, seed + 7919 * k, g);
  });
}

}  // namespace planetary_perception::world
