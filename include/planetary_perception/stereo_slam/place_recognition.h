// Place recognition by bag of binary words (DBoW2 is not in Debian): a vocabulary tree of binary
// descriptors (k-majority clustering, Hamming distance) with idf weights, a keyframe database with
// an inverted index, queried by L1 score (Nister & Stewenius / Galvez-Lopez & Tardos).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "planetary_perception/common/result.h"
#include "planetary_perception/stereo_slam/map.h"

namespace planetary_perception::stereo_slam {

class Vocabulary {
 public:
  /// Trains a tree of `branching`^`levels` leaves on binary descriptors (CV_8U rows, all the same
  /// width) with k-majority (k-means++ seeding from `seed`); idf from the descriptors' images.
  /// images: per training image, its descriptors.
  static Result<Vocabulary> train(const std::vector<cv::Mat>& images, int branching = 10, int levels = 4,
                                  std::uint64_t seed = 1);
  /// Reads / writes a vocabulary file (cv::FileStorage; .yml.gz is compressed). Fails naming the file.
  static Result<Vocabulary> load(const std::string& path);
  Status save(const std::string& path) const;

  bool empty() const;
  int words() const;
  int descriptorBytes() const;
  /// The tf-idf bag-of-words vector of an image's descriptors (L1-normalised).
  BowVector transform(const cv::Mat& descriptors) const;
  /// The similarity score in [0, 1] of two L1-normalised vectors (1 - |a - b|_1 / 2).
  static double score(const BowVector& a, const BowVector& b);

 private:
  struct Node {
    cv::Mat centre;  // one row of descriptorBytes()
    std::vector<int> children;
    int word = -1;  // leaf: word id
  };
  std::vector<Node> nodes_;  // nodes_[0] is the root
  std::vector<double> idf_;  // per word
  int bytes_ = 0;
  int branching_ = 0, levels_ = 0;
  int wordOf(const cv::Mat& descriptor_row) const;
};

struct PlaceCandidate {
  int keyframe;
  double score;
};

class KeyframeDatabase {
 public:
  void add(int keyframe, const BowVector& bow);
  /// Keyframes scoring at least min_score against bow, best first, skipping those in `exclude`
  /// (e.g. the query's covisible neighbours); at most max_results.
  std::vector<PlaceCandidate> query(const BowVector& bow, double min_score, const std::vector<int>& exclude = {},
                                    int max_results = 5) const;
  void clear();
  int size() const { return static_cast<int>(vectors_.size()); }

 private:
  std::vector<std::pair<int, BowVector>> vectors_;
  std::map<int, std::vector<int>> inverted_;  // word -> indices in vectors_
};

}  // namespace planetary_perception::stereo_slam
