#include "planetary_perception/dense_mapping/occupancy_map.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include <octomap/ColorOcTree.h>

namespace planetary_perception::dense_mapping {

namespace {

namespace fs = std::filesystem;
using octomap::OcTreeKey;

// Above this many voxels in the box of a cloud's rays, free voxels are collected in a sorted
// vector rather than a bitmap (16 MB): only for clouds without a range limit.
constexpr std::uint64_t kMaxBitmapVoxels = std::uint64_t{1} << 27;

std::uint64_t pack(const OcTreeKey& k) {
  return (std::uint64_t{k[0]} << 32) | (std::uint64_t{k[1]} << 16) | std::uint64_t{k[2]};
}

OcTreeKey unpack(std::uint64_t p) {
  return OcTreeKey(static_cast<octomap::key_type>(p >> 32), static_cast<octomap::key_type>((p >> 16) & 0xffff),
                   static_cast<octomap::key_type>(p & 0xffff));
}

// The interleaved bits of a key, x lowest: its order is the octree's depth-first child order
// (OctoMap's computeChildIdx), and bits 3l..3l+2 are the child index at level l.
std::uint64_t spread(std::uint64_t v) {
  v = (v | v << 16) & 0x0000ff0000ffULL;
  v = (v | v << 8) & 0x00f00f00f00fULL;
  v = (v | v << 4) & 0x0c30c30c30c3ULL;
  v = (v | v << 2) & 0x249249249249ULL;
  return v;
}
std::uint64_t morton(const OcTreeKey& k) { return spread(k[0]) | spread(k[1]) << 1 | spread(k[2]) << 2; }

// A voxel that points of this cloud fell in, with their colour sums.
struct End {
  std::uint64_t key;  // Morton code
  std::uint32_t r, g, b, n;
};

// A ray's voxel traversal (Amanatides & Woo's 3-D DDA) from a point to the centre of a voxel,
// with the arithmetic of OctoMap's computeRayKeys step by step (float direction and length,
// double crossings), so that it visits exactly the voxels computeRayKeys returns: the start
// voxel and those after it, not the end voxel.
class Ray {
 public:
  /// False when the point lies in the end voxel (no free voxel).
  bool start(const octomap::ColorOcTree& tree, const octomap::point3d& from, const OcTreeKey& from_key,
             const OcTreeKey& end_key) {
    if (from_key == end_key) return false;
    octomap::point3d direction = tree.keyToCoord(end_key) - from;
    const float length = static_cast<float>(direction.norm());
    direction /= length;
    length_ = length;
    const double res = tree.getResolution();
    for (int a = 0; a < 3; ++a) {
      step_[a] = direction(a) > 0.0f ? 1 : direction(a) < 0.0f ? -1 : 0;
      if (step_[a] != 0) {
        double border = tree.keyToCoord(from_key[a]);
        border += static_cast<float>(step_[a] * res * 0.5);
        t_max_[a] = (border - from(a)) / direction(a);
        t_delta_[a] = res / std::fabs(direction(a));
      } else {
        t_max_[a] = t_delta_[a] = std::numeric_limits<double>::max();
      }
    }
    return true;
  }
  int step(int axis) const { return step_[axis]; }
  double tMax(int axis) const { return t_max_[axis]; }
  double tDelta(int axis) const { return t_delta_[axis]; }
  double length() const { return length_; }
  /// Crosses into the next voxel: returns the axis crossed (computeRayKeys' choice on ties).
  int advance() {
    const bool x_first = t_max_[0] < t_max_[1];
    const double m = x_first ? t_max_[0] : t_max_[1];
    const int axis = m < t_max_[2] ? (x_first ? 0 : 1) : 2;
    t_max_[axis] += t_delta_[axis];
    return axis;
  }
  /// Whether the voxel entered last starts beyond the end point (computeRayKeys' guard against
  /// rounding missing the end voxel).
  bool beyondEnd() const { return std::min(std::min(t_max_[0], t_max_[1]), t_max_[2]) > length_; }

 private:
  int step_[3];
  double t_max_[3], t_delta_[3];
  double length_;
};

// Calls f(key) for every voxel of a ray, as computeRayKeys lists them.
template <typename F>
void walkRay(Ray& ray, const OcTreeKey& from_key, const OcTreeKey& end_key, F&& f) {
  OcTreeKey k = from_key;
  f(k);
  for (;;) {
    const int axis = ray.advance();
    k[axis] = static_cast<octomap::key_type>(k[axis] + ray.step(axis));
    if (k == end_key || ray.beyondEnd()) return;
    f(k);
  }
}

// One bit per voxel of a box of keys, for de-duplicating the voxels of many rays without hashing
// or sorting. Rows along z, 8-bit aligned to the keys (bit i of a byte: z = 8 k + i), so that an
// 8x8x8 block of keys is 64 bytes, and visiting the blocks by their Morton code yields the voxels
// in Morton order.
class KeyBitmap {
 public:
  KeyBitmap(const OcTreeKey& lo, const OcTreeKey& hi) {
    for (int a = 0; a < 3; ++a) {
      lo_[a] = lo[a] & ~7u;
      n_[a] = ((hi[a] | 7u) + 1) - lo_[a];  // a multiple of 8
    }
    stride_[0] = std::ptrdiff_t{n_[1]} * n_[2];
    stride_[1] = n_[2];
    stride_[2] = 1;
    bits_.assign(std::size_t{n_[0]} * n_[1] * n_[2] / 8, 0);
  }
  static std::uint64_t voxels(const OcTreeKey& lo, const OcTreeKey& hi) {
    std::uint64_t n = 1;
    for (int a = 0; a < 3; ++a) n *= std::uint64_t{(hi[a] | 7u) + 1 - (lo[a] & ~7u)};
    return n;
  }
  bool contains(const OcTreeKey& k) const {
    for (int a = 0; a < 3; ++a)
      if (k[a] < lo_[a] || k[a] >= lo_[a] + n_[a]) return false;
    return true;
  }
  void set(const OcTreeKey& k) { set(index(k)); }  // k must be in the box
  std::size_t count() const {                      // 8 bytes at a time (a bit count per byte is a libgcc call)
    std::size_t n = 0;
    for (std::size_t i = 0; i < bits_.size(); i += 8) {
      std::uint64_t v;
      std::memcpy(&v, &bits_[i], sizeof v);
      v -= (v >> 1) & 0x5555555555555555ULL;
      v = (v & 0x3333333333333333ULL) + ((v >> 2) & 0x3333333333333333ULL);
      v = (v + (v >> 4)) & 0x0f0f0f0f0f0f0f0fULL;
      n += static_cast<std::size_t>((v * 0x0101010101010101ULL) >> 56);
    }
    return n;
  }

  /// Sets the voxels of a ray from a voxel in the box, as walkRay visits them. False (with some
  /// set) if the ray would leave the box. The same steps as Ray::advance with the state in
  /// registers; the voxel followed as its index in the bitmap, the end as the steps left along
  /// each axis.
  bool setRay(const Ray& ray, const OcTreeKey& from_key, const OcTreeKey& end_key) {
    // Steps left per axis in 21-bit fields, each with a guard bit (20) that a step too many
    // clears: the ray is at the end voxel when all are 0, out of its box (and so maybe out of
    // the bitmap's) when a guard is gone.
    constexpr std::uint64_t kGuards = (std::uint64_t{1} << 20) | (std::uint64_t{1} << 41) | (std::uint64_t{1} << 62);
    std::uint64_t left = kGuards, unit[3];
    std::ptrdiff_t index_step[3];
    for (int a = 0; a < 3; ++a) {
      const int s = ray.step(a), d = static_cast<int>(end_key[a]) - static_cast<int>(from_key[a]);
      if (d * s < 0 || (s == 0 && d != 0)) return false;  // not toward the end (cannot happen)
      left += static_cast<std::uint64_t>(d * s) << (21 * a);
      unit[a] = std::uint64_t{1} << (21 * a);
      index_step[a] = s * stride_[a];
    }
    double t0 = ray.tMax(0), t1 = ray.tMax(1), t2 = ray.tMax(2);
    const double d0 = ray.tDelta(0), d1 = ray.tDelta(1), d2 = ray.tDelta(2), length = ray.length();
    // computeRayKeys' choice: x if t0 < t1 and t0 < t2, else y if t1 < t2, else z; t = the
    // crossing taken, the least, so the distance at which the ray leaves the current voxel.
    const auto cross = [&](double& t) {
      if (t0 < t1) {
        if (t0 < t2) {
          t = t0;
          t0 += d0;
          return 0;
        }
      } else if (t1 < t2) {
        t = t1;
        t1 += d1;
        return 1;
      }
      t = t2;
      t2 += d2;
      return 2;
    };
    std::size_t i = index(from_key);
    set(i);
    double t;
    int axis = cross(t);
    for (;;) {
      left -= unit[axis];
      i += index_step[axis];
      if (left == kGuards) return true;  // at the end voxel
      axis = cross(t);
      if (t > length) return true;  // the voxel starts beyond the end point
      if ((left & kGuards) != kGuards) return false;
      set(i);
    }
  }

  /// Calls f(morton code) for every set voxel, in increasing order.
  template <typename F>
  void forEach(F&& f) const {
    std::vector<std::pair<std::uint64_t, std::size_t>> order;  // block's Morton code, its first byte
    const std::size_t nz = n_[2] / 8, ny = n_[1];
    // The blocks with a voxel set: a pass over the bytes, 8 at a time, rows of a block ORed.
    std::vector<std::uint8_t> any(n_[0] / 8 * (ny / 8) * nz, 0);
    for (unsigned x = 0; x < n_[0]; ++x)
      for (unsigned y = 0; y < ny; ++y) {
        const std::uint8_t* row = &bits_[(x * ny + y) * nz];
        std::uint8_t* block_row = &any[((x / 8) * (ny / 8) + y / 8) * nz];
        for (std::size_t z = 0; z < nz; ++z) block_row[z] |= row[z];
      }
    for (unsigned bx = 0; bx < n_[0] / 8; ++bx)
      for (unsigned by = 0; by < ny / 8; ++by)
        for (unsigned bz = 0; bz < nz; ++bz)
          if (any[(bx * (ny / 8) + by) * nz + bz] != 0)
            order.emplace_back(morton(OcTreeKey(static_cast<octomap::key_type>((lo_[0] >> 3) + bx),
                                                static_cast<octomap::key_type>((lo_[1] >> 3) + by),
                                                static_cast<octomap::key_type>((lo_[2] >> 3) + bz))),
                               ((8 * bx) * ny + 8 * by) * nz + bz);
    std::sort(order.begin(), order.end());
    for (const auto& [code, first] : order) {
      std::uint64_t block[8] = {};  // the block's bits in Morton order
      for (unsigned x = 0; x < 8; ++x)
        for (unsigned y = 0; y < 8; ++y)
          for (unsigned row = bits_[first + (x * std::size_t{n_[1]} + y) * nz]; row != 0; row &= row - 1) {
            const unsigned m = kSpread[x] | kSpread[y] << 1 | kSpread[__builtin_ctz(row)] << 2;
            block[m >> 6] |= std::uint64_t{1} << (m & 63);
          }
      for (unsigned w = 0; w < 8; ++w)
        for (std::uint64_t word = block[w]; word != 0; word &= word - 1)
          f(code << 9 | (w * 64 + static_cast<unsigned>(__builtin_ctzll(word))));
    }
  }

 private:
  static constexpr unsigned kSpread[8] = {0, 1, 8, 9, 64, 65, 72, 73};  // 3 bits to every third bit
  std::size_t index(const OcTreeKey& k) const {
    return ((std::size_t{k[0]} - lo_[0]) * n_[1] + (k[1] - lo_[1])) * n_[2] + (k[2] - lo_[2]);
  }
  void set(std::size_t i) { bits_[i >> 3] |= static_cast<std::uint8_t>(1u << (i & 7)); }

  unsigned lo_[3], n_[3];
  std::ptrdiff_t stride_[3];
  std::vector<std::uint8_t> bits_;
};

std::string extensionOf(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::uint8_t meanOf(std::uint32_t sum, std::uint32_t n) { return static_cast<std::uint8_t>((sum + n / 2) / n); }

// OctoMap's running average (averageNodeColor) on a node in hand, to save a second descent.
void averageColour(octomap::ColorOcTreeNode* node, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  if (node == nullptr) return;
  if (node->isColorSet()) {
    const auto c = node->getColor();
    node->setColor(static_cast<std::uint8_t>((c.r + r) / 2), static_cast<std::uint8_t>((c.g + g) / 2),
                   static_cast<std::uint8_t>((c.b + b) / 2));
  } else {
    node->setColor(r, g, b);
  }
}

std::uint16_t compact(std::uint64_t v) {
  v &= 0x249249249249ULL;
  v = (v | v >> 2) & 0x0c30c30c30c3ULL;
  v = (v | v >> 4) & 0x00f00f00f00fULL;
  v = (v | v >> 8) & 0x0000ff0000ffULL;
  v = (v | v >> 16) & 0xffffULL;
  return static_cast<std::uint16_t>(v);
}
OcTreeKey fromMorton(std::uint64_t m) { return OcTreeKey(compact(m), compact(m >> 1), compact(m >> 2)); }

// LSD radix sort of 49-bit values (a Morton code and a flag), four 13-bit digits: several times
// faster than std::sort on the few hundred thousand updates of a cloud.
void radixSort(std::vector<std::uint64_t>& v) {
  constexpr int kDigit = 13;
  constexpr std::size_t kBuckets = std::size_t{1} << kDigit;
  std::vector<std::uint64_t> tmp(v.size());
  std::vector<std::size_t> count(kBuckets);
  for (int pass = 0; pass < 4; ++pass) {
    const int shift = pass * kDigit;
    std::fill(count.begin(), count.end(), 0);
    for (const std::uint64_t x : v) ++count[(x >> shift) & (kBuckets - 1)];
    std::size_t sum = 0;
    for (std::size_t& c : count) sum += std::exchange(c, sum);
    for (const std::uint64_t x : v) tmp[count[(x >> shift) & (kBuckets - 1)]++] = x;
    v.swap(tmp);
  }
}

// Sorts updates ((Morton << 1) | hit) and keeps one per voxel: the last of a run of equal codes,
// a hit if there is one.
void sortUpdates(std::vector<std::uint64_t>& updates) {
  radixSort(updates);
  std::size_t n = 0;
  for (std::size_t i = 0; i < updates.size(); ++i)
    if (i + 1 == updates.size() || (updates[i + 1] >> 1) != (updates[i] >> 1)) updates[n++] = updates[i];
  updates.resize(n);
}

// Applies updates ((Morton << 1) | hit, increasing, one per voxel) to the leaves in one
// depth-first pass: a descent starts where the previous key's path diverges, and a subtree's
// inner nodes are brought up to date (occupancy and colour from their children, then pruned if
// uniform) when the pass leaves it, which the depth-first order makes final. This is what
// updateNode(key, hit, lazy) for each key and updateInnerOccupancy() do, without a descent from
// the root per key or a pass over the whole tree per cloud. A run of misses covering a whole
// subtree that is unknown or a pruned leaf updates it as one node: expanding it, updating its
// voxels alike and pruning them again gives the same node. on_hit(leaf, i) is called for the
// i-th hit in order.
template <typename OnHit>
void updateInOrder(octomap::ColorOcTree& tree, const std::vector<std::uint64_t>& updates, OnHit&& on_hit) {
  if (updates.empty()) return;
  constexpr int kDepth = 16;
  if (tree.getRoot() == nullptr) tree.updateNode(fromMorton(updates.front() >> 1), 0.0f, true);  // creates the root
  const float hit_log = tree.getProbHitLog(), miss_log = tree.getProbMissLog();
  octomap::ColorOcTreeNode* path[kDepth + 1];
  path[0] = tree.getRoot();
  // Whether n may be pruned, inline: OctoMap's condition (eight childless children of one
  // value) is at least this, so pruneNode is called only when it may succeed.
  const auto may_prune = [&](const octomap::ColorOcTreeNode* n) {
    if (!tree.nodeChildExists(n, 0)) return false;
    const octomap::ColorOcTreeNode* first = tree.getNodeChild(n, 0);
    if (tree.nodeHasChildren(first)) return false;
    for (unsigned i = 1; i < 8; ++i) {
      if (!tree.nodeChildExists(n, i)) return false;
      const octomap::ColorOcTreeNode* c = tree.getNodeChild(n, i);
      if (tree.nodeHasChildren(c) || c->getValue() != first->getValue()) return false;
    }
    return true;
  };
  const auto finish = [&](int depth) {  // the inner node path[depth] is final
    octomap::ColorOcTreeNode* n = path[depth];
    if (!may_prune(n) || !tree.pruneNode(n)) {
      n->updateOccupancyChildren();
      n->updateColorChildren();
    }
  };
  const std::size_t n_updates = updates.size();
  std::size_t hit = 0, next_hit = 0;  // the first hit at or after i
  std::uint64_t prev = 0;
  int top = kDepth;  // the depth of the node updated last (path[top])
  for (std::size_t i = 0; i < n_updates; ++i) {
    const std::uint64_t m = updates[i] >> 1;
    // Depths 0..common are shared with the previous key's path; the deeper ones are final.
    int common = 0;
    if (i > 0) {
      const int level = (63 - __builtin_clzll(m ^ prev)) / 3;
      common = kDepth - 1 - level;
      for (int d = top - 1; d > common; --d) finish(d);
    }
    while (next_hit < n_updates && (next_hit < i || (updates[next_hit] & 1) == 0)) ++next_hit;
    bool created = false;
    int d = common;
    for (; d < kDepth; ++d) {
      octomap::ColorOcTreeNode* n = path[d];
      const int level = kDepth - 1 - d;  // of the child
      const unsigned child = static_cast<unsigned>((m >> (3 * level)) & 7);
      const bool exists = tree.nodeChildExists(n, child);
      if (!exists) {
        // A pruned leaf (childless but not new) stands for its eight children: expand it first.
        if (!created && !tree.nodeHasChildren(n)) {
          tree.expandNode(n);
        } else {
          tree.createNodeChild(n, child);
          created = true;
        }
      }
      octomap::ColorOcTreeNode* c = tree.getNodeChild(n, child);
      path[d + 1] = c;
      if (level > 0 && !tree.nodeHasChildren(c)) {
        // c is unknown (new) or a pruned leaf: one update if misses cover all its voxels.
        const std::uint64_t span = std::uint64_t{1} << (3 * level);
        if ((m & (span - 1)) == 0 && i + span - 1 < n_updates && (updates[i + span - 1] >> 1) == m + span - 1 &&
            next_hit >= i + span) {
          tree.updateNodeLogOdds(c, miss_log);
          i += span - 1;
          break;
        }
      }
    }
    if (d == kDepth) {
      octomap::ColorOcTreeNode* leaf = path[kDepth];
      const bool is_hit = updates[i] & 1;
      tree.updateNodeLogOdds(leaf, is_hit ? hit_log : miss_log);
      if (is_hit) on_hit(leaf, hit++);
      top = kDepth;
    } else {
      top = d + 1;
    }
    prev = updates[i] >> 1;
  }
  for (int d = top - 1; d >= 0; --d) finish(d);
}
}  // namespace

std::string OccupancyMapOptions::problem() const {
  if (!(resolution_m > 0) || !std::isfinite(resolution_m)) return "resolution_m must be positive";
  if (std::isnan(max_range_m) || max_range_m == 0) return "max_range_m must be positive (or negative: no limit)";
  if (!(prob_hit > 0.5 && prob_hit < 1)) return "prob_hit must be in (0.5, 1)";
  if (!(prob_miss > 0 && prob_miss < 0.5)) return "prob_miss must be in (0, 0.5)";
  if (!(clamp_min > 0 && clamp_min < 0.5)) return "clamp_min must be in (0, 0.5)";
  if (!(clamp_max > 0.5 && clamp_max < 1)) return "clamp_max must be in (0.5, 1)";
  return "";
}

OccupancyMap::OccupancyMap(const OccupancyMapOptions& options) : options_(options) {
  if (const std::string p = options.problem(); !p.empty()) throw std::invalid_argument("OccupancyMapOptions: " + p);
  tree_ = std::make_unique<octomap::ColorOcTree>(options.resolution_m);
  tree_->setProbHit(options.prob_hit);
  tree_->setProbMiss(options.prob_miss);
  tree_->setClampingThresMin(options.clamp_min);
  tree_->setClampingThresMax(options.clamp_max);
}

OccupancyMap::~OccupancyMap() = default;
OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;

void OccupancyMap::insert(const Cloud& points, const Eigen::Vector3d& origin) {
  octomap::ColorOcTree& tree = *tree_;
  const octomap::point3d o(static_cast<float>(origin.x()), static_cast<float>(origin.y()),
                           static_cast<float>(origin.z()));
  OcTreeKey origin_key;
  if (!tree.coordToKeyChecked(o, origin_key)) return;  // the origin is outside the tree's cube
  // Points beyond max_range_m are dropped, not truncated to free rays: far stereo depth is too
  // noisy to clear space with, and both modes then see the same points.
  const double max_sq =
      options_.max_range_m < 0 ? std::numeric_limits<double>::infinity() : options_.max_range_m * options_.max_range_m;

  std::vector<End> ends;
  ends.reserve(points.size());
  octomap::Pointcloud scan;
  for (const Point& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    const double dx = p.x - origin.x(), dy = p.y - origin.y(), dz = p.z - origin.z();
    if (dx * dx + dy * dy + dz * dz > max_sq) continue;
    OcTreeKey k;
    if (!tree.coordToKeyChecked(octomap::point3d(p.x, p.y, p.z), k)) continue;
    ends.push_back({morton(k), p.r, p.g, p.b, 1});
    if (!options_.discretised) scan.push_back(p.x, p.y, p.z);
  }
  // Distinct end voxels with their points' colour sums, in Morton order (the tree's depth-first order).
  std::sort(ends.begin(), ends.end(), [](const End& a, const End& b) { return a.key < b.key; });
  std::size_t m = 0;
  for (std::size_t i = 0; i < ends.size(); ++i) {
    if (m > 0 && ends[m - 1].key == ends[i].key) {
      End& e = ends[m - 1];
      e.r += ends[i].r;
      e.g += ends[i].g;
      e.b += ends[i].b;
      ++e.n;
    } else {
      ends[m++] = ends[i];
    }
  }
  ends.resize(m);
  if (ends.empty()) return;

  if (!options_.discretised) {
    // The baseline: a ray per point, as octomap_server inserts (inner nodes kept up to date).
    tree.insertPointCloud(scan, o, -1.0, false, false);
    for (const End& e : ends)
      tree.averageNodeColor(fromMorton(e.key), meanOf(e.r, e.n), meanOf(e.g, e.n), meanOf(e.b, e.n));
    return;
  }

  OcTreeKey lo = origin_key, hi = origin_key;
  for (const End& e : ends) {
    const OcTreeKey k = fromMorton(e.key);
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], k[a]);
      hi[a] = std::max(hi[a], k[a]);
    }
  }
  // A ray to each distinct end voxel's centre; a ray's voxels lie in the box of its two ends.
  // Updates in the tree's depth-first order, one per voxel: (Morton code << 1) | hit, a hit if a
  // point ended in the voxel (the end voxels, ends' order), else a miss.
  std::vector<std::uint64_t> updates;
  Ray ray;
  if (KeyBitmap::voxels(lo, hi) <= kMaxBitmapVoxels) {
    KeyBitmap free(lo, hi);
    // Voxels of rays that left the box. A ray ends at a voxel centre, far (in rounding terms) from
    // the end voxel's faces, so none should; but the bitmap's bounds must not rest on that.
    std::vector<std::uint64_t> outside;
    std::vector<std::size_t> left;
    for (std::size_t i = 0; i < ends.size(); ++i) {
      const OcTreeKey end_key = fromMorton(ends[i].key);
      if (ray.start(tree, o, origin_key, end_key) && !free.setRay(ray, origin_key, end_key)) left.push_back(i);
    }
    for (const std::size_t i : left) {
      const OcTreeKey end_key = fromMorton(ends[i].key);
      ray.start(tree, o, origin_key, end_key);
      walkRay(ray, origin_key, end_key, [&](const OcTreeKey& k) {
        if (free.contains(k))
          free.set(k);
        else
          outside.push_back(morton(k) << 1);
      });
    }
    updates.reserve(free.count() + ends.size());
    std::size_t h = 0;  // merge the hits into the ordered free voxels
    free.forEach([&](std::uint64_t code) {
      for (; h < ends.size() && ends[h].key <= code; ++h) updates.push_back(ends[h].key << 1 | 1);
      if (updates.empty() || (updates.back() >> 1) != code) updates.push_back(code << 1);
    });
    for (; h < ends.size(); ++h) updates.push_back(ends[h].key << 1 | 1);
    if (!outside.empty()) {
      updates.insert(updates.end(), outside.begin(), outside.end());
      sortUpdates(updates);
    }
  } else {
    for (const End& e : ends) {
      const OcTreeKey end_key = fromMorton(e.key);
      if (ray.start(tree, o, origin_key, end_key))
        walkRay(ray, origin_key, end_key, [&](const OcTreeKey& k) { updates.push_back(morton(k) << 1); });
    }
    for (const End& e : ends) updates.push_back(e.key << 1 | 1);
    sortUpdates(updates);
  }
  updateInOrder(tree, updates, [&](octomap::ColorOcTreeNode* leaf, std::size_t hit) {
    const End& e = ends[hit];
    averageColour(leaf, meanOf(e.r, e.n), meanOf(e.g, e.n), meanOf(e.b, e.n));
  });
}

void OccupancyMap::clear() { tree_->clear(); }

namespace {

// Calls f(key, colour) for every finest voxel of the occupied leaves (pruned leaves expanded).
template <typename F>
void forEachOccupiedVoxel(const octomap::ColorOcTree& tree, F&& f) {
  const unsigned max_depth = tree.getTreeDepth();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const auto colour = it->getColor();
    const unsigned diff = max_depth - it.getDepth();
    const OcTreeKey key = it.getKey();
    if (diff == 0) {
      f(key, colour);
      continue;
    }
    // A coarser leaf's key is its centre: corner + half its size (OctoMap's adjustKeyAtDepth).
    const unsigned size = 1u << diff, half = size >> 1;
    for (unsigned x = 0; x < size; ++x)
      for (unsigned y = 0; y < size; ++y)
        for (unsigned z = 0; z < size; ++z)
          f(OcTreeKey(static_cast<octomap::key_type>(key[0] - half + x),
                      static_cast<octomap::key_type>(key[1] - half + y),
                      static_cast<octomap::key_type>(key[2] - half + z)),
            colour);
  }
}

}  // namespace

Cloud OccupancyMap::occupiedCentres() const {
  std::vector<std::pair<std::uint64_t, octomap::ColorOcTreeNode::Color>> voxels;
  forEachOccupiedVoxel(*tree_, [&](const OcTreeKey& k, const auto& c) { voxels.emplace_back(pack(k), c); });
  std::sort(voxels.begin(), voxels.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  Cloud cloud;
  cloud.reserve(voxels.size());
  for (const auto& [k, c] : voxels) {
    const octomap::point3d centre = tree_->keyToCoord(unpack(k));
    Point p;
    p.x = centre.x();
    p.y = centre.y();
    p.z = centre.z();
    p.r = c.r;
    p.g = c.g;
    p.b = c.b;
    cloud.push_back(p);
  }
  return cloud;
}

std::size_t OccupancyMap::occupiedCount() const {
  std::size_t n = 0;
  forEachOccupiedVoxel(*tree_, [&](const OcTreeKey&, const auto&) { ++n; });
  return n;
}

std::size_t OccupancyMap::memoryBytes() const { return tree_->memoryUsage(); }

Status OccupancyMap::write(const std::string& path) const {
  const std::string ext = extensionOf(path);
  if (ext != ".bt" && ext != ".ot")
    return Status::failure(path + ": unknown OctoMap extension '" + ext + "' (.bt or .ot)");
  const fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !fs::is_directory(parent, ec))
    return Status::failure(path + ": cannot write it, folder " + parent.string() + " does not exist");
  // writeBinaryConst: the binary format keeps only occupied / free, so nothing needs pruning first.
  const bool ok = ext == ".bt" ? tree_->writeBinaryConst(path) : tree_->write(path);
  if (!ok) return Status::failure(path + ": cannot write it (not writable?)");
  return okStatus();
}

Result<OccupancyMap> OccupancyMap::read(const std::string& path) {
  using R = Result<OccupancyMap>;
  const std::string ext = extensionOf(path);
  if (ext != ".bt" && ext != ".ot") return R::failure(path + ": unknown OctoMap extension '" + ext + "' (.bt or .ot)");
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return R::failure(path + ": no such file");
  std::unique_ptr<octomap::ColorOcTree> tree;
  if (ext == ".ot") {
    std::unique_ptr<octomap::AbstractOcTree> any(octomap::AbstractOcTree::read(path));
    if (!any) return R::failure(path + ": not an OctoMap .ot file");
    auto* colour = dynamic_cast<octomap::ColorOcTree*>(any.get());
    if (colour == nullptr) return R::failure(path + ": holds a " + any->getTreeType() + ", not a ColorOcTree");
    any.release();
    tree.reset(colour);
  } else {
    tree = std::make_unique<octomap::ColorOcTree>(0.1);
    if (!tree->readBinary(path)) return R::failure(path + ": not an OctoMap .bt file");
  }
  // OctoMap files hold the resolution but not the sensor model: the probabilities are the tree's
  // (OctoMap's defaults).
  OccupancyMapOptions options;
  options.resolution_m = tree->getResolution();
  options.prob_hit = tree->getProbHit();
  options.prob_miss = tree->getProbMiss();
  options.clamp_min = tree->getClampingThresMin();
  options.clamp_max = tree->getClampingThresMax();
  OccupancyMap map(options);
  map.tree_ = std::move(tree);
  return R::success(std::move(map));
}

}  // namespace planetary_perception::dense_mapping
