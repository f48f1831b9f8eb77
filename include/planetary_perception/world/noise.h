// Seeded, platform-independent procedural noise for terrain relief and textures: integer hashing
// (no std:: distributions, whose output differs between standard libraries), value noise with
// quintic interpolation and analytic gradients, and fractal sums whose octaves can stop at a
// wavelength (to avoid aliasing in a pixel footprint).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include <Eigen/Core>

namespace planetary_perception::world {

/// A 64-bit mix (splitmix64 finaliser).
inline std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

/// Hash of integer lattice coordinates to [0, 1): one mix of the coordinates times large odd
/// constants (the noise's hot path; quality is ample for textures).
inline double hash01(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  const std::uint64_t h = mix64(static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ULL ^
                                static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4FULL ^
                                static_cast<std::uint64_t>(z) * 0x165667B19E3779F9ULL ^ seed);
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

/// FNV-1a of a string, mixed: a seed from a name that, unlike std::hash, is the same everywhere.
inline std::uint64_t hashString(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001b3ULL;
  return mix64(h);
}

/// A small deterministic random generator (splitmix64 stream) for scene layout.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() { return mix64(state_++ * 0x2545F4914F6CDD1DULL + 1); }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal (Box-Muller).
  double normal() {
    const double u1 = std::max(uniform(), 1e-300), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
  int uniformInt(int lo, int hi_inclusive) { return lo + static_cast<int>(uniform() * (hi_inclusive - lo + 1)); }

 private:
  std::uint64_t state_;
};

/// Value noise in [-1, 1] at p, with its gradient (per unit of p) when grad is non-null.
double valueNoise3(const Eigen::Vector3d& p, std::uint64_t seed, Eigen::Vector3d* grad = nullptr);
double valueNoise2(double x, double y, std::uint64_t seed, Eigen::Vector2d* grad = nullptr);

/// Fractal sum of octaves: sum_k gain^k noise(p * lacunarity^k / wavelength). Octaves whose
/// wavelength falls under min_wavelength fade out (the last one smoothly), so a texture seen from
/// far away does not alias. Normalised to about [-1, 1].
struct Fbm {
  double wavelength = 1.0;
  int octaves = 5;
  double gain = 0.5;
  double lacunarity = 2.0;
  std::uint64_t seed = 1;

  double operator()(const Eigen::Vector3d& p, double min_wavelength = 0.0, Eigen::Vector3d* grad = nullptr) const;
  double operator()(double x, double y, double min_wavelength = 0.0, Eigen::Vector2d* grad = nullptr) const;
};

}  // namespace planetary_perception::world
