#include "planetary_perception/stereo_slam/place_recognition.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>
#include <unordered_map>

#include <opencv2/core/hal/hal.hpp>
#include <opencv2/core/persistence.hpp>

namespace planetary_perception::stereo_slam {

namespace {

constexpr int kIterations = 10;  // k-majority rounds per node (it usually settles in fewer)

int hamming(const std::uint8_t* a, const std::uint8_t* b, int bytes) { return cv::hal::normHamming(a, b, bytes); }

// A uniform double in [0, 1) from the generator's bits (std distributions differ between
// standard libraries; this keeps a seed's vocabulary the same everywhere).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Descriptors as rows of one contiguous buffer, indexed by position.
struct DescriptorSet {
  std::vector<std::uint8_t> data;
  int bytes = 0;
  const std::uint8_t* row(int i) const { return data.data() + static_cast<std::size_t>(i) * bytes; }
};

// Per-bit majority of the members: the binary "mean" of k-majority.
void majority(const DescriptorSet& set, const std::vector<int>& members, std::uint8_t* centre) {
  const int bits = set.bytes * 8;
  std::vector<int> ones(static_cast<std::size_t>(bits), 0);
  for (const int m : members) {
    const std::uint8_t* r = set.row(m);
    for (int byte = 0; byte < set.bytes; ++byte) {
      const unsigned v = r[byte];
      if (!v) continue;
      for (int bit = 0; bit < 8; ++bit) ones[static_cast<std::size_t>(byte * 8 + bit)] += (v >> bit) & 1u;
    }
  }
  const int half = static_cast<int>(members.size());
  for (int byte = 0; byte < set.bytes; ++byte) {
    unsigned v = 0;
    for (int bit = 0; bit < 8; ++bit)
      if (2 * ones[static_cast<std::size_t>(byte * 8 + bit)] > half) v |= 1u << bit;
    centre[byte] = static_cast<std::uint8_t>(v);
  }
}

// k-majority of members: k-means++ seeding, then alternate assignment and majority. Returns the
// centres (k rows, fewer when the members have fewer distinct values) and each one's members.
void kMajority(const DescriptorSet& set, const std::vector<int>& members, int k, std::mt19937_64& rng,
               std::vector<std::vector<std::uint8_t>>* centres, std::vector<std::vector<int>>* clusters) {
  const int n = static_cast<int>(members.size());
  const int bytes = set.bytes;
  centres->clear();
  const auto addCentre = [&](int member) {
    const std::uint8_t* r = set.row(members[static_cast<std::size_t>(member)]);
    centres->emplace_back(r, r + bytes);
  };
  addCentre(static_cast<int>(rng() % static_cast<std::uint64_t>(n)));
  std::vector<double> d2(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double d = hamming(set.row(members[static_cast<std::size_t>(i)]), centres->back().data(), bytes);
    d2[static_cast<std::size_t>(i)] = d * d;
  }
  while (static_cast<int>(centres->size()) < k) {
    double total = 0;
    for (const double v : d2) total += v;
    if (total <= 0) break;  // every member equals a centre already
    const double target = uniform01(rng) * total;
    double acc = 0;
    int pick = n - 1;
    for (int i = 0; i < n; ++i) {
      acc += d2[static_cast<std::size_t>(i)];
      if (acc > target && d2[static_cast<std::size_t>(i)] > 0) {
        pick = i;
        break;
      }
    }
    addCentre(pick);
    for (int i = 0; i < n; ++i) {
      const double d = hamming(set.row(members[static_cast<std::size_t>(i)]), centres->back().data(), bytes);
      d2[static_cast<std::size_t>(i)] = std::min(d2[static_cast<std::size_t>(i)], d * d);
    }
  }

  std::vector<int> assignment(static_cast<std::size_t>(n), -1);
  const auto assign = [&]() {
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      const std::uint8_t* r = set.row(members[static_cast<std::size_t>(i)]);
      int best = 0, best_d = std::numeric_limits<int>::max();
      for (int c = 0; c < static_cast<int>(centres->size()); ++c) {
        const int d = hamming(r, (*centres)[static_cast<std::size_t>(c)].data(), bytes);
        if (d < best_d) best_d = d, best = c;
      }
      if (assignment[static_cast<std::size_t>(i)] != best) changed = true;
      assignment[static_cast<std::size_t>(i)] = best;
    }
    clusters->assign(centres->size(), {});
    for (int i = 0; i < n; ++i)
      (*clusters)[static_cast<std::size_t>(assignment[static_cast<std::size_t>(i)])].push_back(
          members[static_cast<std::size_t>(i)]);
    return changed;
  };
  for (int it = 0; it < kIterations; ++it) {
    if (!assign() && it > 0) break;
    for (std::size_t c = 0; c < centres->size(); ++c)
      if (!(*clusters)[c].empty()) majority(set, (*clusters)[c], (*centres)[c].data());
  }
  assign();  // the members of the final centres, as the tree's descent will see them
  // Drop clusters that ended up empty.
  std::size_t kept = 0;
  for (std::size_t c = 0; c < centres->size(); ++c) {
    if ((*clusters)[c].empty()) continue;
    if (kept != c) {  // a self-move would empty the vectors
      (*centres)[kept] = std::move((*centres)[c]);
      (*clusters)[kept] = std::move((*clusters)[c]);
    }
    ++kept;
  }
  centres->resize(kept);
  clusters->resize(kept);
}

bool readMat(const cv::FileNode& node, int type, cv::Mat* out) {
  if (node.empty() || !node.isMap()) return false;
  cv::Mat m;
  node >> m;
  if (m.empty() || m.type() != type) return false;
  *out = m;
  return true;
}

}  // namespace

Result<Vocabulary> Vocabulary::train(const std::vector<cv::Mat>& images, int branching, int levels,
                                     std::uint64_t seed) {
  using R = Result<Vocabulary>;
  if (branching < 2)
    return R::failure("vocabulary: branching must be at least 2 (is " + std::to_string(branching) + ")");
  if (levels < 1) return R::failure("vocabulary: levels must be at least 1 (is " + std::to_string(levels) + ")");
  if (std::pow(static_cast<double>(branching), levels) > 1e7)
    return R::failure("vocabulary: branching^levels is too large (over 10 million words)");

  DescriptorSet set;
  int used_images = 0;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const cv::Mat& d = images[i];
    if (d.empty()) continue;
    if (d.type() != CV_8UC1)
      return R::failure("vocabulary: the descriptors of training image " + std::to_string(i) +
                        " are not binary (CV_8U rows)");
    if (set.bytes == 0) set.bytes = d.cols;
    if (d.cols != set.bytes)
      return R::failure("vocabulary: training image " + std::to_string(i) + " has " + std::to_string(d.cols) +
                        "-byte descriptors, the first had " + std::to_string(set.bytes));
    for (int r = 0; r < d.rows; ++r)
      set.data.insert(set.data.end(), d.ptr<std::uint8_t>(r), d.ptr<std::uint8_t>(r) + d.cols);
    ++used_images;
  }
  const int total = set.bytes ? static_cast<int>(set.data.size() / static_cast<std::size_t>(set.bytes)) : 0;
  if (total < branching)
    return R::failure("vocabulary: " + std::to_string(total) + " training descriptors are too few for branching " +
                      std::to_string(branching));

  Vocabulary voc;
  voc.bytes_ = set.bytes;
  voc.branching_ = branching;
  voc.levels_ = levels;
  voc.nodes_.push_back(Node{cv::Mat::zeros(1, set.bytes, CV_8U), {}, -1});

  // Breadth first, so that node and word ids follow the levels.
  struct Pending {
    int node, depth;
    std::vector<int> members;
  };
  std::deque<Pending> queue;
  std::vector<int> all(static_cast<std::size_t>(total));
  for (int i = 0; i < total; ++i) all[static_cast<std::size_t>(i)] = i;
  queue.push_back({0, 0, std::move(all)});
  std::mt19937_64 rng(seed);
  int words = 0;
  std::vector<std::vector<std::uint8_t>> centres;
  std::vector<std::vector<int>> clusters;
  while (!queue.empty()) {
    Pending p = std::move(queue.front());
    queue.pop_front();
    bool leaf = p.depth >= levels || p.members.size() < 2;
    if (!leaf) {
      kMajority(set, p.members, branching, rng, &centres, &clusters);
      leaf = centres.size() < 2;  // identical descriptors: nothing to split
    }
    if (leaf) {
      voc.nodes_[static_cast<std::size_t>(p.node)].word = words++;
      continue;
    }
    for (std::size_t c = 0; c < centres.size(); ++c) {
      const int id = static_cast<int>(voc.nodes_.size());
      Node child;
      child.centre = cv::Mat(1, set.bytes, CV_8U);
      std::memcpy(child.centre.data, centres[c].data(), static_cast<std::size_t>(set.bytes));
      voc.nodes_.push_back(std::move(child));
      voc.nodes_[static_cast<std::size_t>(p.node)].children.push_back(id);
      queue.push_back({id, p.depth + 1, std::move(clusters[c])});
    }
  }

  // idf = log(N / n_i), n_i the training images whose descriptors fall in word i.
  std::vector<int> images_with(static_cast<std::size_t>(words), 0);
  for (const cv::Mat& d : images) {
    if (d.empty()) continue;
    std::set<int> seen;
    for (int r = 0; r < d.rows; ++r) seen.insert(voc.wordOf(d.row(r)));
    for (const int w : seen) ++images_with[static_cast<std::size_t>(w)];
  }
  voc.idf_.resize(static_cast<std::size_t>(words));
  for (int w = 0; w < words; ++w)
    voc.idf_[static_cast<std::size_t>(w)] =
        std::log(static_cast<double>(used_images) / std::max(1, images_with[static_cast<std::size_t>(w)]));
  return R::success(std::move(voc));
}

Status Vocabulary::save(const std::string& path) const {
  if (empty()) return Status::failure("cannot save an empty vocabulary to " + path);
  const int n = static_cast<int>(nodes_.size());
  cv::Mat centres(n, bytes_, CV_8U), child_counts(1, n, CV_32S), words(1, n, CV_32S);
  std::vector<int> children;
  for (int i = 0; i < n; ++i) {
    const Node& node = nodes_[static_cast<std::size_t>(i)];
    node.centre.copyTo(centres.row(i));
    child_counts.at<int>(i) = static_cast<int>(node.children.size());
    words.at<int>(i) = node.word;
    children.insert(children.end(), node.children.begin(), node.children.end());
  }
  const cv::Mat idf = cv::Mat(idf_, true).reshape(1, 1);
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    if (!fs.isOpened()) return Status::failure("cannot write the vocabulary file " + path);
    fs << "format"
       << "planetary_perception_vocabulary_1";
    fs << "branching" << branching_ << "levels" << levels_ << "bytes" << bytes_;
    fs << "centres" << centres << "child_counts" << child_counts;
    if (!children.empty()) fs << "children" << cv::Mat(children, true).reshape(1, 1);
    fs << "words" << words << "idf" << idf;
    fs.release();
  } catch (const cv::Exception& e) {
    return Status::failure("cannot write the vocabulary file " + path + ": " + e.what());
  }
  return okStatus();
}

Result<Vocabulary> Vocabulary::load(const std::string& path) {
  using R = Result<Vocabulary>;
  if (!std::ifstream(path).good()) return R::failure("cannot open the vocabulary file " + path);
  const auto corrupt = [&](const std::string& what) {
    return R::failure("corrupt vocabulary file " + path + ": " + what);
  };
  Vocabulary voc;
  cv::Mat centres, child_counts, children, words, idf;
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) return corrupt("not an OpenCV FileStorage file");
    if (static_cast<std::string>(fs["format"]) != "planetary_perception_vocabulary_1")
      return corrupt("no planetary_perception_vocabulary_1 format tag");
    if (!fs["branching"].isInt() || !fs["levels"].isInt() || !fs["bytes"].isInt())
      return corrupt("branching, levels or bytes missing");
    voc.branching_ = static_cast<int>(fs["branching"]);
    voc.levels_ = static_cast<int>(fs["levels"]);
    voc.bytes_ = static_cast<int>(fs["bytes"]);
    if (!readMat(fs["centres"], CV_8U, &centres) || !readMat(fs["child_counts"], CV_32S, &child_counts) ||
        !readMat(fs["words"], CV_32S, &words) || !readMat(fs["idf"], CV_64F, &idf))
      return corrupt("centres, child_counts, words or idf missing or of the wrong type");
    fs["children"] >> children;  // absent when the root is the only word
    if (!children.empty() && children.type() != CV_32S) return corrupt("children of the wrong type");
  } catch (const cv::Exception& e) {
    return corrupt(std::string("unreadable (") + e.what() + ")");
  }
  const int n = centres.rows;
  if (voc.branching_ < 2 || voc.levels_ < 1 || voc.bytes_ < 1 || centres.cols != voc.bytes_)
    return corrupt("inconsistent branching, levels or descriptor size");
  if (static_cast<int>(child_counts.total()) != n || static_cast<int>(words.total()) != n)
    return corrupt("child_counts or words do not match the centres");
  const int n_words = static_cast<int>(idf.total());
  voc.idf_.assign(idf.ptr<double>(), idf.ptr<double>() + n_words);
  std::vector<bool> has_parent(static_cast<std::size_t>(n), false), word_seen(static_cast<std::size_t>(n_words), false);
  std::size_t next_child = 0;
  voc.nodes_.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    Node& node = voc.nodes_[static_cast<std::size_t>(i)];
    node.centre = centres.row(i).clone();
    const int count = child_counts.ptr<int>()[i];
    if (count < 0 || next_child + static_cast<std::size_t>(count) > children.total())
      return corrupt("the children lists are truncated");
    for (int c = 0; c < count; ++c) {
      const int child = children.ptr<int>()[next_child++];
      // Children come after their parent (breadth-first order), which also rules out cycles.
      if (child <= i || child >= n || has_parent[static_cast<std::size_t>(child)])
        return corrupt("bad child index " + std::to_string(child) + " of node " + std::to_string(i));
      has_parent[static_cast<std::size_t>(child)] = true;
      node.children.push_back(child);
    }
    node.word = words.ptr<int>()[i];
    if (count == 0) {
      if (node.word < 0 || node.word >= n_words || word_seen[static_cast<std::size_t>(node.word)])
        return corrupt("bad word id at leaf " + std::to_string(i));
      word_seen[static_cast<std::size_t>(node.word)] = true;
    } else if (node.word != -1) {
      return corrupt("inner node " + std::to_string(i) + " has a word id");
    }
  }
  if (next_child != children.total()) return corrupt("extra children");
  for (int i = 1; i < n; ++i)
    if (!has_parent[static_cast<std::size_t>(i)]) return corrupt("node " + std::to_string(i) + " has no parent");
  if (std::find(word_seen.begin(), word_seen.end(), false) != word_seen.end()) return corrupt("unused word ids");
  for (const double v : voc.idf_)
    if (!std::isfinite(v) || v < 0) return corrupt("invalid idf weights");
  if (voc.empty()) return corrupt("no words");
  return R::success(std::move(voc));
}

bool Vocabulary::empty() const { return idf_.empty() || nodes_.empty(); }
int Vocabulary::words() const { return static_cast<int>(idf_.size()); }
int Vocabulary::descriptorBytes() const { return bytes_; }

int Vocabulary::wordOf(const cv::Mat& descriptor_row) const {
  const std::uint8_t* d = descriptor_row.ptr<std::uint8_t>(0);
  int node = 0;
  while (!nodes_[static_cast<std::size_t>(node)].children.empty()) {
    int best = -1, best_d = std::numeric_limits<int>::max();
    for (const int c : nodes_[static_cast<std::size_t>(node)].children) {
      const int dist = hamming(d, nodes_[static_cast<std::size_t>(c)].centre.ptr<std::uint8_t>(0), bytes_);
      if (dist < best_d) best_d = dist, best = c;
    }
    node = best;
  }
  return nodes_[static_cast<std::size_t>(node)].word;
}

BowVector Vocabulary::transform(const cv::Mat& descriptors) const {
  BowVector bow;
  if (empty() || descriptors.empty()) return bow;
  if (descriptors.type() != CV_8UC1 || descriptors.cols != bytes_)
    throw std::invalid_argument("Vocabulary::transform: descriptors of " + std::to_string(descriptors.cols) +
                                " bytes (type " + std::to_string(descriptors.type()) + "), the vocabulary has " +
                                std::to_string(bytes_) + "-byte binary ones");
  // tf * idf; tf's 1/n cancels in the L1 normalisation.
  for (int r = 0; r < descriptors.rows; ++r) {
    const int w = wordOf(descriptors.row(r));
    bow[w] += idf_[static_cast<std::size_t>(w)];
  }
  double sum = 0;
  for (auto it = bow.begin(); it != bow.end();) {
    if (it->second <= 0) {
      it = bow.erase(it);  // a word of every training image says nothing about the place
    } else {
      sum += it->second;
      ++it;
    }
  }
  if (sum <= 0) return {};
  for (auto& [w, v] : bow) v /= sum;
  return bow;
}

double Vocabulary::score(const BowVector& a, const BowVector& b) {
  double l1 = 0;
  auto ia = a.begin();
  auto ib = b.begin();
  while (ia != a.end() || ib != b.end()) {
    if (ib == b.end() || (ia != a.end() && ia->first < ib->first)) {
      l1 += std::abs(ia->second);
      ++ia;
    } else if (ia == a.end() || ib->first < ia->first) {
      l1 += std::abs(ib->second);
      ++ib;
    } else {
      l1 += std::abs(ia->second - ib->second);
      ++ia;
      ++ib;
    }
  }
  return std::clamp(1.0 - 0.5 * l1, 0.0, 1.0);
}

void KeyframeDatabase::add(int keyframe, const BowVector& bow) {
  const int index = static_cast<int>(vectors_.size());
  vectors_.emplace_back(keyframe, bow);
  for (const auto& [word, weight] : bow) inverted_[word].push_back(index);
}

std::vector<PlaceCandidate> KeyframeDatabase::query(const BowVector& bow, double min_score,
                                                    const std::vector<int>& exclude, int max_results) const {
  // For L1-normalised non-negative vectors 1 - |a - b|_1 / 2 = sum over shared words of min(a_i, b_i),
  // so only the keyframes sharing a word with the query need a look, through the inverted index.
  const std::set<int> skip(exclude.begin(), exclude.end());
  std::unordered_map<int, double> scores;  // index in vectors_ -> score
  for (const auto& [word, weight] : bow) {
    const auto it = inverted_.find(word);
    if (it == inverted_.end()) continue;
    for (const int index : it->second) {
      const auto& [kf, other] = vectors_[static_cast<std::size_t>(index)];
      if (skip.count(kf)) continue;
      scores[index] += std::min(weight, other.at(word));
    }
  }
  std::vector<PlaceCandidate> out;
  for (const auto& [index, s] : scores)
    if (s >= min_score) out.push_back({vectors_[static_cast<std::size_t>(index)].first, std::min(s, 1.0)});
  std::sort(out.begin(), out.end(), [](const PlaceCandidate& a, const PlaceCandidate& b) {
    return a.score != b.score ? a.score > b.score : a.keyframe < b.keyframe;
  });
  if (max_results >= 0 && static_cast<int>(out.size()) > max_results) out.resize(static_cast<std::size_t>(max_results));
  return out;
}

void KeyframeDatabase::clear() {
  vectors_.clear();
  inverted_.clear();
}

}  // namespace planetary_perception::stereo_slam
