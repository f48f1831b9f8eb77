#include "planetary_perception/dense_mapping/voxel_map.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace planetary_perception::dense_mapping {

namespace {

// 21 bits per axis, offset so that negative indices pack: +-2^20 voxels (+-52 km at 5 cm).
constexpr int kBits = 21;
constexpr std::int64_t kOffset = std::int64_t{1} << (kBits - 1);
constexpr std::uint64_t kMask = (std::uint64_t{1} << kBits) - 1;
constexpr std::uint64_t kInvalid = ~std::uint64_t{0};  // no packed key has all 64 bits set
// Positions are summed as integers of this step (0.1 mm) so that removal undoes insertion exactly.
constexpr double kPositionUnit = 1e-4;

std::int64_t unpackAxis(std::uint64_t key, int shift) {
  return static_cast<std::int64_t>((key >> shift) & kMask) - kOffset;
}

}  // namespace

std::string VoxelMapOptions::problem() const {
  if (!(resolution_m > 0) || !std::isfinite(resolution_m)) return "resolution_m must be positive";
  if (min_hits < 1) return "min_hits must be at least 1";
  return "";
}

VoxelMap::VoxelMap(const VoxelMapOptions& options) : options_(options) {
  if (const std::string p = options.problem(); !p.empty()) throw std::invalid_argument("VoxelMapOptions: " + p);
}

std::uint64_t VoxelMap::key(const Point& p) const {
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return kInvalid;
  const double inv = 1.0 / options_.resolution_m;
  std::uint64_t k = 0;
  for (const float c : {p.x, p.y, p.z}) {
    const std::int64_t i = static_cast<std::int64_t>(std::floor(c * inv)) + kOffset;
    if (i < 0 || i > static_cast<std::int64_t>(kMask)) return kInvalid;  // beyond the packable range
    k = (k << kBits) | static_cast<std::uint64_t>(i);
  }
  return k;
}

std::vector<std::pair<std::uint64_t, std::uint32_t>> VoxelMap::keyed(const Cloud& points) const {
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keys;
  keys.reserve(points.size());
  for (std::uint32_t i = 0; i < points.size(); ++i)
    if (const std::uint64_t k = key(points[i]); k != kInvalid) keys.emplace_back(k, i);
  std::sort(keys.begin(), keys.end());
  return keys;
}

void VoxelMap::insert(const Cloud& points) { add(points, +1); }

void VoxelMap::remove(const Cloud& points) { add(points, -1); }

void VoxelMap::add(const Cloud& points, int sign) {
  const auto keys = keyed(points);
  const double res = options_.resolution_m;
  for (std::size_t i = 0; i < keys.size();) {
    const std::uint64_t k = keys[i].first;
    Voxel sums;
    const double corner[3] = {unpackAxis(k, 2 * kBits) * res, unpackAxis(k, kBits) * res, unpackAxis(k, 0) * res};
    for (; i < keys.size() && keys[i].first == k; ++i) {
      const Point& p = points[keys[i].second];
      ++sums.points;
      sums.r += p.r, sums.g += p.g, sums.b += p.b;
      sums.x += std::llround((p.x - corner[0]) / kPositionUnit);
      sums.y += std::llround((p.y - corner[1]) / kPositionUnit);
      sums.z += std::llround((p.z - corner[2]) / kPositionUnit);
    }
    if (sign > 0) {
      Voxel& v = voxels_[k];
      ++v.hits;
      v.points += sums.points;
      v.r += sums.r, v.g += sums.g, v.b += sums.b;
      v.x += sums.x, v.y += sums.y, v.z += sums.z;
      continue;
    }
    const auto it = voxels_.find(k);
    if (it == voxels_.end()) continue;  // not inserted: nothing to undo
    Voxel& v = it->second;
    if (--v.hits == 0 || v.points <= sums.points) {
      voxels_.erase(it);
      continue;
    }
    // Guarded so that removing points that were never inserted cannot wrap the sums.
    v.points -= sums.points;
    v.r -= std::min(v.r, sums.r), v.g -= std::min(v.g, sums.g), v.b -= std::min(v.b, sums.b);
    v.x -= sums.x, v.y -= sums.y, v.z -= sums.z;
  }
}

void VoxelMap::clear() { voxels_.clear(); }

Cloud VoxelMap::occupied() const {
  std::vector<std::uint64_t> keys;
  keys.reserve(voxels_.size());
  for (const auto& [k, v] : voxels_)
    if (v.hits >= static_cast<std::uint32_t>(options_.min_hits)) keys.push_back(k);
  // The hash map's order depends on its history (rehashes, erasures); the key order does not.
  std::sort(keys.begin(), keys.end());
  Cloud cloud;
  cloud.reserve(keys.size());
  const double res = options_.resolution_m;
  for (const std::uint64_t k : keys) {
    const Voxel& v = voxels_.at(k);
    Point p;
    const auto at = [&](int shift, std::int64_t sum) {
      const double offset = options_.centroid ? kPositionUnit * static_cast<double>(sum) / v.points : 0.5 * res;
      return static_cast<float>(unpackAxis(k, shift) * res + offset);
    };
    p.x = at(2 * kBits, v.x);
    p.y = at(kBits, v.y);
    p.z = at(0, v.z);
    const auto mean = [&](std::uint32_t sum) { return static_cast<std::uint8_t>((sum + v.points / 2) / v.points); };
    p.r = mean(v.r);
    p.g = mean(v.g);
    p.b = mean(v.b);
    cloud.push_back(p);
  }
  return cloud;
}

std::size_t VoxelMap::voxelCount() const { return voxels_.size(); }

std::size_t VoxelMap::occupiedCount() const {
  return static_cast<std::size_t>(std::count_if(voxels_.begin(), voxels_.end(), [&](const auto& kv) {
    return kv.second.hits >= static_cast<std::uint32_t>(options_.min_hits);
  }));
}

std::size_t VoxelMap::memoryBytes() const {
  // libstdc++: one pointer per bucket; a node is a next pointer and the pair (the hash of an
  // integer key is not cached), allocated by malloc with an 8-byte header in 16-byte steps.
  const std::size_t payload = sizeof(void*) + sizeof(std::pair<const std::uint64_t, Voxel>);
  const std::size_t node = (payload + sizeof(void*) + 15) / 16 * 16;
  return voxels_.bucket_count() * sizeof(void*) + voxels_.size() * node;
}

}  // namespace planetary_perception::dense_mapping
