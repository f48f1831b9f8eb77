#include "planetary_perception/tube_localization/benchmark.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <opencv2/imgproc.hpp>

namespace planetary_perception::tube_localization {

namespace {

/// Splits one CSV line; fields may be quoted ("" inside quotes is a quote).
std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t k = 0; k < line.size(); ++k) {
    const char c = line[k];
    if (quoted) {
      if (c == '"' && k + 1 < line.size() && line[k + 1] == '"')
        fields.back() += '"', ++k;
      else if (c == '"')
        quoted = false;
      else
        fields.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

/// The header before the sigma column (files of earlier runs).
const char* const kHeaderWithoutSigma =
    "reference,query,success,matches,inliers,rms_px,tube_translation_mm,tube_rotation_deg,reason";
/// The header before the channel column.
const char* const kHeaderWithoutChannel =
    "reference,query,success,matches,inliers,rms_px,tube_translation_mm,tube_rotation_deg,tube_sigma_mm,reason";

}  // namespace

std::string pairCsvHeader() {
  return "reference,query,success,matches,inliers,rms_px,tube_translation_mm,tube_rotation_deg,tube_sigma_mm,channel,"
         "reason";
}

std::string toCsvLine(const PairResult& r) {
  char numbers[200];
  std::snprintf(numbers, sizeof numbers, "%d,%d,%d,%.4f,%.4f,%.4f,%.4f", r.success ? 1 : 0, r.matches, r.inliers,
                r.rms_px, r.translation_mm, r.rotation_deg, r.sigma_mm);
  return r.reference + "," + r.query + "," + numbers + "," + (r.light_channel ? "light" : "plain") + "," +
         quoted(r.reason);
}

Result<std::vector<PairResult>> readPairCsv(const std::string& path) {
  using R = Result<std::vector<PairResult>>;
  std::ifstream in(path);
  if (!in) return R::failure(path + ": cannot read");
  std::string line;
  if (!std::getline(in, line) ||
      (line != pairCsvHeader() && line != kHeaderWithoutChannel && line != kHeaderWithoutSigma))
    return R::failure(path + ": line 1 is not the header '" + pairCsvHeader() + "'");
  const std::size_t fields = line == pairCsvHeader() ? 11 : line == kHeaderWithoutChannel ? 10 : 9;
  std::vector<PairResult> rows;
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    const auto f = splitCsv(line);
    PairResult r;
    try {
      if (f.size() != fields) throw std::invalid_argument(std::to_string(fields) + " fields expected");
      r.reference = f[0], r.query = f[1];
      r.success = std::stoi(f[2]) != 0;
      r.matches = std::stoi(f[3]), r.inliers = std::stoi(f[4]);
      r.rms_px = std::stod(f[5]), r.translation_mm = std::stod(f[6]), r.rotation_deg = std::stod(f[7]);
      if (fields >= 10) r.sigma_mm = std::stod(f[8]);
      if (fields == 11) {
        if (f[9] != "plain" && f[9] != "light") throw std::invalid_argument("channel '" + f[9] + "'");
        r.light_channel = f[9] == "light";
      }
      r.reason = f.back();
    } catch (const std::exception& e) {
      return R::failure(path + ":" + std::to_string(n) + ": not a pair result (" + e.what() + ")");
    }
    rows.push_back(std::move(r));
  }
  return R::success(std::move(rows));
}

std::optional<std::pair<int, int>> parseShard(const std::string& text) {
  int k = 0, n = 0;
  char rest = 0;
  if (std::sscanf(text.c_str(), "%d/%d%c", &k, &n, &rest) != 2 || n < 1 || k < 0 || k >= n) return std::nullopt;
  return std::pair{k, n};
}

SuccessRange successRange(const std::vector<std::tuple<double, double, bool>>& pairs) {
  SuccessRange range;
  for (const auto& [a, b, success] : pairs) {
    auto& [n, s] = range.by_difference[static_cast<int>(std::lround(std::abs(a - b)))];
    ++n, s += success;
  }
  for (const auto& [d, ns] : range.by_difference) {
    if (ns.second != ns.first) break;
    range.every_up_to_deg = d;
  }
  return range;
}

cv::Mat renderErrorTable(const std::string& title, const std::vector<std::string>& rows,
                         const std::vector<std::string>& columns, const std::vector<std::vector<TableCell>>& cells,
                         double max_mm) {
  const int cell = 44, font = cv::FONT_HERSHEY_SIMPLEX;
  const double scale = 0.38;
  int label_w = 0;
  for (const auto& r : rows) label_w = std::max(label_w, cv::getTextSize(r, font, scale, 1, nullptr).width);
  int label_h = 0;
  for (const auto& c : columns) label_h = std::max(label_h, cv::getTextSize(c, font, scale, 1, nullptr).width);
  const int left = label_w + 12, top = label_h + 40, bar = 60;
  const int width = left + cell * static_cast<int>(columns.size()) + bar,
            height = top + cell * static_cast<int>(rows.size()) + 10;
  const int title_w = cv::getTextSize(title, font, 0.5, 1, nullptr).width + 16;
  cv::Mat image(std::max(height, top + 200), std::max(width, title_w), CV_8UC3, cv::Scalar::all(255));
  cv::putText(image, title, {8, 20}, font, 0.5, cv::Scalar::all(0), 1, cv::LINE_AA);

  cv::Mat ramp(256, 1, CV_8UC1);
  for (int k = 0; k < 256; ++k) ramp.at<std::uint8_t>(k) = static_cast<std::uint8_t>(k);
  cv::Mat colours;
  cv::applyColorMap(ramp, colours, cv::COLORMAP_VIRIDIS);
  const auto colour = [&](double mm) {
    const int k = static_cast<int>(std::clamp(mm / max_mm, 0.0, 1.0) * 255);
    const cv::Vec3b c = colours.at<cv::Vec3b>(k);
    return cv::Scalar(c[0], c[1], c[2]);
  };

  // Column labels rotated: drawn on a strip, then turned by 90 degrees.
  cv::Mat strip(cell * static_cast<int>(columns.size()) + 1, label_h + 8, CV_8UC3, cv::Scalar::all(255));
  for (std::size_t c = 0; c < columns.size(); ++c)
    cv::putText(strip, columns[c], {4, static_cast<int>(c) * cell + cell / 2 + 4}, font, scale, cv::Scalar::all(0), 1,
                cv::LINE_AA);
  cv::Mat turned;
  cv::rotate(strip, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  turned.copyTo(image(cv::Rect(left, top - turned.rows - 2, turned.cols, turned.rows)));

  for (std::size_t r = 0; r < rows.size(); ++r) {
    const int y = top + static_cast<int>(r) * cell;
    cv::putText(image, rows[r], {4, y + cell / 2 + 4}, font, scale, cv::Scalar::all(0), 1, cv::LINE_AA);
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const TableCell& t = cells[r][c];
      const cv::Rect box(left + static_cast<int>(c) * cell, y, cell, cell);
      const cv::Scalar fill = !t.evaluated ? cv::Scalar::all(0)
                              : !t.success ? cv::Scalar::all(160)
                                           : colour(t.translation_mm);
      cv::rectangle(image, box, fill, cv::FILLED);
      cv::rectangle(image, box, cv::Scalar::all(255), 1);
      if (t.evaluated && t.success) {
        char text[16];
        std::snprintf(text, sizeof text, t.translation_mm < 10 ? "%.1f" : "%.0f", t.translation_mm);
        const bool dark = t.translation_mm < 0.6 * max_mm;
        cv::putText(image, text, {box.x + 6, box.y + cell / 2 + 4}, font, scale,
                    dark ? cv::Scalar::all(255) : cv::Scalar::all(0), 1, cv::LINE_AA);
      }
    }
  }
  // Colour bar: 0 at the bottom, max_mm at the top.
  const int bx = left + cell * static_cast<int>(columns.size()) + 12, bh = 160;
  for (int k = 0; k < bh; ++k)
    cv::line(image, {bx, top + bh - k}, {bx + 14, top + bh - k}, colour(max_mm * k / (bh - 1)));
  char text[32];
  std::snprintf(text, sizeof text, "%.0f mm", max_mm);
  cv::putText(image, text, {bx - 2, top - 4}, font, scale, cv::Scalar::all(0), 1, cv::LINE_AA);
  cv::putText(image, "0", {bx + 2, top + bh + 14}, font, scale, cv::Scalar::all(0), 1, cv::LINE_AA);
  return image;
}

}  // namespace planetary_perception::tube_localization
