#include "planetary_perception/skyline_localization/database.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "planetary_perception/common/progress.h"

namespace planetary_perception::skyline {
namespace {

constexpr char kMagic[8] = {'P', 'P', 'S', 'K', 'Y', 'D', 'B', '\n'};
constexpr std::uint32_t kVersion = 1;

std::string number(double v) {
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

std::string headerText(const SkylineDatabase& db) {
  std::ostringstream s;
  s << "dem_identity=" << db.dem_identity << "\n"
    << "centre_x_m=" << number(db.grid.centre_x_m) << "\ncentre_y_m=" << number(db.grid.centre_y_m)
    << "\nspan_x_m=" << number(db.grid.span_x_m) << "\nspan_y_m=" << number(db.grid.span_y_m)
    << "\nspacing_m=" << number(db.grid.spacing_m) << "\nazimuth_step_deg=" << number(db.render.azimuth_step_deg)
    << "\nview_horizon_m=" << number(db.render.view_horizon_m) << "\ncurvature=" << (db.render.curvature ? 1 : 0)
    << "\nplanet_radius_m=" << number(db.render.planet_radius_m)
    << "\ncamera_height_m=" << number(db.render.camera_height_m) << "\n";
  return s.str();
}

}  // namespace

int CandidateGrid::cols() const { return static_cast<int>(std::floor(span_x_m / spacing_m + 1e-9)) + 1; }
int CandidateGrid::rows() const { return static_cast<int>(std::floor(span_y_m / spacing_m + 1e-9)) + 1; }

Eigen::Vector2d CandidateGrid::position(int index) const {
  const int c = index % cols(), r = index / cols();
  return {centre_x_m + (c - (cols() - 1) / 2.0) * spacing_m, centre_y_m + (r - (rows() - 1) / 2.0) * spacing_m};
}

std::string CandidateGrid::problem() const {
  if (!(spacing_m > 0)) return "spacing_m must be positive";
  if (!(span_x_m >= 0) || !(span_y_m >= 0)) return "span_x_m and span_y_m must be zero or positive";
  if (static_cast<double>(span_x_m / spacing_m + 1) * (span_y_m / spacing_m + 1) > 4e6)
    return "more than 4 million candidates: widen spacing_m or narrow the spans";
  return "";
}

bool CandidateGrid::operator==(const CandidateGrid& o) const {
  return centre_x_m == o.centre_x_m && centre_y_m == o.centre_y_m && span_x_m == o.span_x_m && span_y_m == o.span_y_m &&
         spacing_m == o.spacing_m;
}

std::size_t SkylineDatabase::memoryBytes() const {
  return valid.size() * sizeof(std::uint8_t) + ground_z_m.size() * sizeof(float) +
         elevation.size() * sizeof(std::int16_t);
}

Result<SkylineDatabase> buildDatabase(const Dem& dem, const CandidateGrid& grid, const PanoramaOptions& render,
                                      const BuildOptions& options) {
  using R = Result<SkylineDatabase>;
  if (const std::string why = grid.problem(); !why.empty()) return R::failure("candidate grid: " + why);
  if (const std::string why = render.problem(); !why.empty()) return R::failure("render options: " + why);
  if (dem.cols() < 2 || dem.rows() < 2) return R::failure("the DEM needs at least 2 x 2 cells");
  SkylineDatabase db;
  db.grid = grid;
  db.render = render;
  db.dem_identity = dem.identity;
  const int n = grid.size(), bins = render.bins();
  db.valid.assign(n, 0);
  db.ground_z_m.assign(n, std::nanf(""));
  db.elevation.assign(static_cast<std::size_t>(n) * bins, 0);

  const PanoramaRenderer renderer(dem, render);
  Progress progress(n, "candidates", options.progress);
  std::atomic<int> next{0};
  auto work = [&] {
    for (int i; (i = next++) < n;) {
      const Eigen::Vector2d p = grid.position(i);
      const Result<Panorama> pano = renderer.render(p.x(), p.y());
      if (pano) {
        db.valid[i] = 1;
        db.ground_z_m[i] = static_cast<float>(dem.heightAt(p.x(), p.y()));
        std::int16_t* out = db.elevation.data() + static_cast<std::size_t>(i) * bins;
        for (int b = 0; b < bins; ++b)
          out[b] = static_cast<std::int16_t>(
              std::clamp(std::lround(pano->elevation_rad[b] / SkylineDatabase::kElevationUnitRad), -32767L, 32767L));
      }
      progress.advance();
    }
  };
  const int threads = options.threads > 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  progress.finish();
  if (std::none_of(db.valid.begin(), db.valid.end(), [](std::uint8_t v) { return v != 0; }))
    return R::failure("no candidate of the grid lies on the DEM's data");
  return R::success(std::move(db));
}

Status saveDatabase(const SkylineDatabase& db, const std::string& path) {
  // Written beside the target and renamed, so that a failed write never leaves half a database.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) return Status::failure(path + ": cannot write the database");
    const std::string header = headerText(db);
    const std::uint32_t header_len = static_cast<std::uint32_t>(header.size());
    const std::uint32_t sizes[3] = {static_cast<std::uint32_t>(db.grid.cols()),
                                    static_cast<std::uint32_t>(db.grid.rows()),
                                    static_cast<std::uint32_t>(db.render.bins())};
    out.write(kMagic, sizeof kMagic);
    out.write(reinterpret_cast<const char*>(&kVersion), sizeof kVersion);
    out.write(reinterpret_cast<const char*>(&header_len), sizeof header_len);
    out.write(header.data(), header.size());
    out.write(reinterpret_cast<const char*>(sizes), sizeof sizes);
    out.write(reinterpret_cast<const char*>(db.valid.data()), db.valid.size());
    out.write(reinterpret_cast<const char*>(db.ground_z_m.data()), db.ground_z_m.size() * sizeof(float));
    out.write(reinterpret_cast<const char*>(db.elevation.data()), db.elevation.size() * sizeof(std::int16_t));
    if (!out) return Status::failure(path + ": writing the database failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Status::failure(path + ": cannot move the database into place: " + ec.message());
  return okStatus();
}

Result<SkylineDatabase> loadDatabase(const std::string& path) {
  using R = Result<SkylineDatabase>;
  std::ifstream in(path, std::ios::binary);
  if (!in) return R::failure(path + ": no such skyline database (build one with skyline_database_build)");
  char magic[8];
  std::uint32_t version = 0, header_len = 0;
  in.read(magic, sizeof magic);
  if (!in || std::memcmp(magic, kMagic, sizeof kMagic) != 0) return R::failure(path + ": not a skyline database");
  in.read(reinterpret_cast<char*>(&version), sizeof version);
  if (version != kVersion)
    return R::failure(path + ": skyline database version " + std::to_string(version) + ", this build reads " +
                      std::to_string(kVersion) + ": rebuild it");
  in.read(reinterpret_cast<char*>(&header_len), sizeof header_len);
  if (!in || header_len > 1 << 20) return R::failure(path + ": truncated header");
  std::string header(header_len, '\0');
  in.read(header.data(), header_len);
  std::map<std::string, std::string> kv;
  std::istringstream lines(header);
  for (std::string line; std::getline(lines, line);)
    if (const auto eq = line.find('='); eq != std::string::npos) kv[line.substr(0, eq)] = line.substr(eq + 1);
  SkylineDatabase db;
  try {
    db.dem_identity = kv.at("dem_identity");
    db.grid.centre_x_m = std::stod(kv.at("centre_x_m"));
    db.grid.centre_y_m = std::stod(kv.at("centre_y_m"));
    db.grid.span_x_m = std::stod(kv.at("span_x_m"));
    db.grid.span_y_m = std::stod(kv.at("span_y_m"));
    db.grid.spacing_m = std::stod(kv.at("spacing_m"));
    db.render.azimuth_step_deg = std::stod(kv.at("azimuth_step_deg"));
    db.render.view_horizon_m = std::stod(kv.at("view_horizon_m"));
    db.render.curvature = kv.at("curvature") == "1";
    db.render.planet_radius_m = std::stod(kv.at("planet_radius_m"));
    db.render.camera_height_m = std::stod(kv.at("camera_height_m"));
  } catch (const std::exception&) {
    return R::failure(path + ": its header lacks a field or has a malformed one");
  }
  if (!db.grid.problem().empty() || !db.render.problem().empty())
    return R::failure(path + ": bad grid or render options");
  std::uint32_t sizes[3];
  in.read(reinterpret_cast<char*>(sizes), sizeof sizes);
  const int n = db.grid.size(), bins = db.render.bins();
  if (!in || sizes[0] != static_cast<std::uint32_t>(db.grid.cols()) ||
      sizes[1] != static_cast<std::uint32_t>(db.grid.rows()) || sizes[2] != static_cast<std::uint32_t>(bins))
    return R::failure(path + ": its sizes do not match its grid and render options");
  db.valid.resize(n);
  db.ground_z_m.resize(n);
  db.elevation.resize(static_cast<std::size_t>(n) * bins);
  in.read(reinterpret_cast<char*>(db.valid.data()), n);
  in.read(reinterpret_cast<char*>(db.ground_z_m.data()), n * sizeof(float));
  in.read(reinterpret_cast<char*>(db.elevation.data()), db.elevation.size() * sizeof(std::int16_t));
  if (!in)
    return R::failure(path + ": truncated (expected " + std::to_string(n) + " candidates of " + std::to_string(bins) +
                      " bins)");
  if (in.peek() != std::char_traits<char>::eof()) return R::failure(path + ": has trailing bytes");
  return R::success(std::move(db));
}

std::string mismatch(const SkylineDatabase& db, const Dem& dem, const PanoramaOptions& render,
                     const CandidateGrid* grid) {
  if (db.dem_identity != dem.identity)
    return "the database was built from another DEM (identity " + db.dem_identity + ", this DEM " + dem.identity + ")";
  if (!(db.render == render))
    return "the database was rendered with other options (azimuth step " + number(db.render.azimuth_step_deg) +
           " deg, view horizon " + number(db.render.view_horizon_m) + " m, curvature " +
           (db.render.curvature ? "on" : "off") + ", camera height " + number(db.render.camera_height_m) + " m)";
  if (grid && !(db.grid == *grid))
    return "the database has another candidate grid (centre " + number(db.grid.centre_x_m) + ", " +
           number(db.grid.centre_y_m) + ", span " + number(db.grid.span_x_m) + " x " + number(db.grid.span_y_m) +
           ", spacing " + number(db.grid.spacing_m) + " m)";
  return "";
}

}  // namespace planetary_perception::skyline
