// Results of the all-pairs benchmark (the tube-localization paper's Section 7): one row per
// ordered pair of captures, as CSV that shards write and a merge reads back, and the error tables
// of the paper's Figs. 6 to 12 (reference configurations down, query configurations across,
// colour = tube translation error, grey = failure).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <opencv2/core.hpp>

#include "planetary_perception/common/result.h"

namespace planetary_perception::tube_localization {

struct PairResult {
  std::string reference, query;  ///< capture ids
  bool success = false;
  int matches = 0, inliers = 0;
  double rms_px = 0, translation_mm = 0, rotation_deg = 0;  ///< Eq. 13 (successes only)
  std::string reason;                                       ///< of a failure
  /// The tube's predicted 1-sigma position error, root of the trace of its covariance [mm]
  /// (successes; 0: unknown, as in files written before it).
  double sigma_mm = 0;
  bool light_channel = false;  ///< the motion came from the light channel's features
};

std::string pairCsvHeader();
std::string toCsvLine(const PairResult& r);
/// Reads files written with pairCsvHeader / toCsvLine (or before the sigma or the channel
/// column); fails naming the file and line.
Result<std::vector<PairResult>> readPairCsv(const std::string& path);

/// "k/N" with 0 <= k < N; empty on a malformed value.
std::optional<std::pair<int, int>> parseShard(const std::string& text);

/// The paper's success range: pairs and successes by the difference of the two view angles
/// (rounded to a degree), and the largest difference up to which every pair succeeds (-1: not
/// every pair of the smallest difference).
struct SuccessRange {
  std::map<int, std::pair<int, int>> by_difference;  ///< degrees -> (pairs, successes)
  int every_up_to_deg = -1;
};
/// One (reference angle, query angle, success) per pair [deg].
SuccessRange successRange(const std::vector<std::tuple<double, double, bool>>& pairs);

/// One cell of an error table: not evaluated, failed, or a translation error [mm].
struct TableCell {
  bool evaluated = false;
  bool success = false;
  double translation_mm = 0;
};

/// The table as a BGR image: a title, row and column labels, each cell coloured by its error on a
/// 0..max_mm scale (viridis; beyond max_mm the top colour) with its value, grey for failures,
/// black for pairs not evaluated, and a colour bar.
cv::Mat renderErrorTable(const std::string& title, const std::vector<std::string>& rows,
                         const std::vector<std::string>& columns, const std::vector<std::vector<TableCell>>& cells,
                         double max_mm);

}  // namespace planetary_perception::tube_localization
