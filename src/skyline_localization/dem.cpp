#include "planetary_perception/skyline_localization/dem.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <cpl_conv.h>
#include <gdal_priv.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>

namespace planetary_perception::skyline {
namespace {

struct DatasetCloser {
  void operator()(GDALDataset* ds) const { GDALClose(ds); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

std::string gdalError() {
  const char* msg = CPLGetLastErrorMsg();
  return msg && *msg ? msg : "no detail from GDAL";
}

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = 1469598103934665603ULL) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

// Value noise on an integer lattice, smoothly interpolated: the basis of the synthetic relief.
double latticeValue(long ix, long iy, std::uint64_t seed) {
  std::uint64_t h = seed ^ (static_cast<std::uint64_t>(ix) * 0x9E3779B97F4A7C15ULL) ^
                    (static_cast<std::uint64_t>(iy) * 0xC2B2AE3D27D4EB4FULL);
  h ^= h >> 31;
  h *= 0xBF58476D1CE4E5B9ULL;
  h ^= h >> 29;
  return static_cast<double>(h >> 11) / 9007199254740992.0 * 2.0 - 1.0;  // [-1, 1)
}

double valueNoise(double x, double y, std::uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const long ix = static_cast<long>(fx), iy = static_cast<long>(fy);
  const double tx = x - fx, ty = y - fy;
  const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
  const double a = latticeValue(ix, iy, seed), b = latticeValue(ix + 1, iy, seed);
  const double c = latticeValue(ix, iy + 1, seed), d = latticeValue(ix + 1, iy + 1, seed);
  return (a + (b - a) * sx) * (1 - sy) + (c + (d - c) * sx) * sy;
}

/// Ridged multifractal in [0, 1]: sharp crests, as eroded mountain ranges have.
double ridged(double x, double y, int octaves, std::uint64_t seed) {
  double sum = 0, amp = 1, norm = 0, freq = 1;
  for (int o = 0; o < octaves; ++o) {
    const double r = 1.0 - std::abs(valueNoise(x * freq + 17.3 * o, y * freq - 9.1 * o, seed + o));
    sum += amp * r * r;
    norm += amp;
    amp *= 0.5;
    freq *= 2.03;
  }
  return sum / norm;
}

double fbm(double x, double y, int octaves, std::uint64_t seed) {
  double sum = 0, amp = 1, norm = 0, freq = 1;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * valueNoise(x * freq + 5.7 * o, y * freq + 3.1 * o, seed + 100 + o);
    norm += amp;
    amp *= 0.5;
    freq *= 2.0;
  }
  return sum / norm;
}

bool looksGeographic(const double gt[6], int cols, int rows) {
  const double x1 = gt[0] + gt[1] * cols, y1 = gt[3] + gt[5] * rows;
  return std::abs(gt[1]) < 0.01 && gt[0] >= -180 && x1 <= 360 && std::min(gt[3], y1) >= -90 &&
         std::max(gt[3], y1) <= 90;
}

}  // namespace

bool Dem::contains(double x, double y) const {
  return cols() > 0 && x >= x0_m && x <= xMax() && y >= yMin() && y <= y_max_m;
}

double Dem::heightAt(double x, double y) const {
  if (!contains(x, y)) return std::nan("");
  const double fc = (x - x0_m) / cell_m, fr = (y_max_m - y) / cell_m;
  const int c = std::min(static_cast<int>(fc), cols() - 2), r = std::min(static_cast<int>(fr), rows() - 2);
  if (c < 0 || r < 0) return cols() == 1 || rows() == 1 ? height.at<float>(0, 0) : std::nan("");
  const double tx = fc - c, ty = fr - r;
  const float* r0 = height.ptr<float>(r);
  const float* r1 = height.ptr<float>(r + 1);
  return (r0[c] * (1 - tx) + r0[c + 1] * tx) * (1 - ty) + (r1[c] * (1 - tx) + r1[c + 1] * tx) * ty;  // NaN spreads
}

void Dem::fingerprint() {
  // The grid to the micrometre, so that it survives a round trip through a file's geotransform.
  const long long grid[3] = {std::llround(x0_m * 1e6), std::llround(y_max_m * 1e6), std::llround(cell_m * 1e6)};
  std::uint64_t h = fnv1a(grid, sizeof grid);
  const int size[2] = {cols(), rows()};
  h = fnv1a(size, sizeof size, h);
  for (int r = 0; r < rows(); ++r) h = fnv1a(height.ptr<float>(r), sizeof(float) * cols(), h);
  char text[32];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  identity = text;
}

std::string DemLoadOptions::problem() const {
  if (projection != "tmerc" && projection != "utm") return "projection must be tmerc or utm, not '" + projection + "'";
  if (!(cell_m >= 0)) return "cell_m must be zero or positive";
  if (source_crs.empty()) return "source_crs must not be empty (auto, metric or a CRS)";
  return "";
}

Result<Dem> loadDem(const std::string& path, const DemLoadOptions& options) {
  using R = Result<Dem>;
  if (const std::string why = options.problem(); !why.empty()) return R::failure("DEM load options: " + why);
  GDALAllRegister();
  CPLErrorReset();
  DatasetPtr src(static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly)));
  if (!src) return R::failure(path + ": GDAL cannot open it as a raster: " + gdalError());
  if (src->GetRasterCount() < 1) return R::failure(path + ": has no raster band");
  double gt[6];
  if (src->GetGeoTransform(gt) != CE_None) return R::failure(path + ": has no geotransform (georeferencing)");
  if (gt[2] != 0 || gt[4] != 0 || gt[1] <= 0 || gt[5] >= 0)
    return R::failure(path + ": needs a north-up geotransform (no rotation, rows from north to south)");
  const int cols = src->GetRasterXSize(), rows = src->GetRasterYSize();

  // What the source's coordinates are.
  OGRSpatialReference srs;
  srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  bool geographic = false, metric = false;
  std::string source_note;
  if (options.source_crs == "metric") {
    metric = true;
  } else if (options.source_crs != "auto") {
    if (srs.SetFromUserInput(options.source_crs.c_str()) != OGRERR_NONE)
      return R::failure(path + ": source_crs '" + options.source_crs + "' is not a CRS GDAL knows");
    geographic = srs.IsGeographic();
    metric = !geographic;
  } else if (const char* wkt = src->GetProjectionRef(); wkt && *wkt) {
    if (srs.importFromWkt(wkt) != OGRERR_NONE) return R::failure(path + ": its CRS cannot be read");
    geographic = srs.IsGeographic();
    metric = !geographic;
  } else if (looksGeographic(gt, cols, rows)) {
    srs.SetWellKnownGeogCS("WGS84");
    geographic = true;
    source_note = " (no CRS in the file; bounds taken as WGS 84 longitudes and latitudes)";
  } else {
    metric = true;
  }

  Dem dem;
  if (metric) {
    if (std::abs(gt[1] + gt[5]) > 1e-6 * gt[1])
      return R::failure(path + ": metric rasters need square cells (" + std::to_string(gt[1]) + " x " +
                        std::to_string(-gt[5]) + "); reproject it, or give source_crs so it can be");
    dem.height = cv::Mat(rows, cols, CV_32FC1);
    int has_nodata = 0;
    GDALRasterBand* band = src->GetRasterBand(1);
    const double nodata = band->GetNoDataValue(&has_nodata);
    if (band->RasterIO(GF_Read, 0, 0, cols, rows, dem.height.ptr<float>(), cols, rows, GDT_Float32, 0, 0) != CE_None)
      return R::failure(path + ": GDAL read failed: " + gdalError());
    if (has_nodata && !std::isnan(nodata))
      dem.height.forEach<float>([&](float& z, const int*) {
        if (z == static_cast<float>(nodata)) z = std::nanf("");
      });
    dem.cell_m = gt[1];
    dem.x0_m = gt[0] + gt[1] / 2;
    dem.y_max_m = gt[3] + gt[5] / 2;
    dem.frame = "metric as stored";
  } else {
    // Geographic: warp to a metric frame about the centre, bilinear, Float32 with NaN no-data.
    const double lon = gt[0] + gt[1] * cols / 2, lat = gt[3] + gt[5] * rows / 2;
    OGRSpatialReference dst;
    dst.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    const char* datum = srs.GetAttrValue("DATUM");
    if (options.projection == "utm") {
      dst.SetWellKnownGeogCS("WGS84");
      dst.SetUTM(static_cast<int>(std::floor((lon + 180) / 6)) + 1, lat >= 0);
    } else {
      dst.CopyGeogCSFrom(&srs);
      dst.SetTM(lat, lon, 1.0, 0.0, 0.0);
    }
    double cell = options.cell_m;
    if (cell <= 0) {
      const double a = srs.GetSemiMajor();
      const double dx = gt[1] * M_PI / 180 * a * std::cos(lat * M_PI / 180), dy = -gt[5] * M_PI / 180 * a;
      cell = std::min(dx, dy);
    }
    char* src_wkt = nullptr;
    char* dst_wkt = nullptr;
    srs.exportToWkt(&src_wkt);
    dst.exportToWkt(&dst_wkt);
    const std::string cell_text = std::to_string(cell);
    std::vector<std::string> args{"-of", "MEM",      "-s_srs",  src_wkt,   "-t_srs",     dst_wkt,
                                  "-r",  "bilinear", "-ot",     "Float32", "-dstnodata", "nan",
                                  "-tr", cell_text,  cell_text, "-tap"};  // cells aligned on multiples of the cell:
                                                                          // origin on a cell corner
    CPLFree(src_wkt);
    CPLFree(dst_wkt);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    GDALWarpAppOptions* wopt = GDALWarpAppOptionsNew(argv.data(), nullptr);
    GDALDatasetH in = src.get();
    int usage_error = 0;
    DatasetPtr warped(static_cast<GDALDataset*>(GDALWarp("", nullptr, 1, &in, wopt, &usage_error)));
    GDALWarpAppOptionsFree(wopt);
    if (!warped) return R::failure(path + ": reprojection to a metric frame failed: " + gdalError());
    double wt[6];
    warped->GetGeoTransform(wt);
    const int wc = warped->GetRasterXSize(), wr = warped->GetRasterYSize();
    dem.height = cv::Mat(wr, wc, CV_32FC1);
    if (warped->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, wc, wr, dem.height.ptr<float>(), wc, wr, GDT_Float32, 0, 0) !=
        CE_None)
      return R::failure(path + ": reading the reprojected grid failed: " + gdalError());
    dem.cell_m = wt[1];
    dem.x0_m = wt[0] + wt[1] / 2;
    dem.y_max_m = wt[3] + wt[5] / 2;
    char text[160];
    std::snprintf(text, sizeof text, "%s about %.5f%c %.5f%c (%s), %.2f m cells%s",
                  options.projection == "utm" ? "UTM" : "transverse Mercator", std::abs(lat), lat >= 0 ? 'N' : 'S',
                  std::abs(lon), lon >= 0 ? 'E' : 'W', datum ? datum : "datum unknown", dem.cell_m,
                  source_note.c_str());
    dem.frame = text;
  }
  bool any = false;
  dem.height.forEach<float>([&](float& z, const int*) {
    if (!std::isfinite(z)) z = std::nanf("");
  });
  for (int r = 0; r < dem.rows() && !any; ++r)
    for (int c = 0; c < dem.cols() && !any; ++c) any = std::isfinite(dem.height.at<float>(r, c));
  if (!any) return R::failure(path + ": has no valid height (all no-data)");
  dem.fingerprint();
  return R::success(std::move(dem));
}

Status saveDem(const Dem& dem, const std::string& path) {
  GDALAllRegister();
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (!driver) return Status::failure("GDAL has no GTiff driver");
  char** options = CSLSetNameValue(nullptr, "COMPRESS", "DEFLATE");
  DatasetPtr ds(driver->Create(path.c_str(), dem.cols(), dem.rows(), 1, GDT_Float32, options));
  CSLDestroy(options);
  if (!ds) return Status::failure(path + ": GDAL cannot create the file: " + gdalError());
  double gt[6] = {dem.x0_m - dem.cell_m / 2, dem.cell_m, 0, dem.y_max_m + dem.cell_m / 2, 0, -dem.cell_m};
  ds->SetGeoTransform(gt);
  ds->SetMetadataItem("frame", dem.frame.c_str());
  ds->SetMetadataItem("units", "m");
  GDALRasterBand* band = ds->GetRasterBand(1);
  band->SetNoDataValue(std::nan(""));
  cv::Mat data = dem.height.isContinuous() ? dem.height : dem.height.clone();
  if (band->RasterIO(GF_Write, 0, 0, data.cols, data.rows, data.ptr<float>(), data.cols, data.rows, GDT_Float32, 0,
                     0) != CE_None)
    return Status::failure(path + ": GDAL write failed: " + gdalError());
  return okStatus();
}

std::string SyntheticDemConfig::problem() const {
  if (kind != "mountains" && kind != "craters" && kind != "plains")
    return "kind must be mountains, craters or plains, not '" + kind + "'";
  if (!(cell_m > 0)) return "cell_m must be positive";
  if (!(size_m >= 2 * cell_m)) return "size_m must be at least two cells";
  if (size_m / cell_m > 20000) return "size_m / cell_m must be 20000 or less";
  if (!(relief_m >= 0)) return "relief_m must be zero or positive";
  return "";
}

Result<Dem> syntheticDem(const SyntheticDemConfig& cfg) {
  if (const std::string why = cfg.problem(); !why.empty()) return Result<Dem>::failure("synthetic DEM: " + why);
  const int n = static_cast<int>(std::round(cfg.size_m / cfg.cell_m)) + 1;
  Dem dem;
  dem.cell_m = cfg.cell_m;
  dem.x0_m = -(n - 1) * cfg.cell_m / 2;
  dem.y_max_m = (n - 1) * cfg.cell_m / 2;
  dem.height = cv::Mat(n, n, CV_32FC1);
  dem.frame = "synthetic " + cfg.kind + " (seed " + std::to_string(cfg.seed) + ")";
  const std::uint64_t seed = cfg.seed * 0x9E3779B97F4A7C15ULL + 7;

  struct Crater {
    double x, y, radius;
  };
  std::vector<Crater> craters;
  if (cfg.kind == "craters") {
    const int count = std::max(3, static_cast<int>(cfg.size_m * cfg.size_m / 4e6));
    for (int k = 0; k < count; ++k) {
      const double u = 0.5 + 0.5 * latticeValue(k, 1, seed), v = 0.5 + 0.5 * latticeValue(k, 2, seed);
      const double s = 0.5 + 0.5 * latticeValue(k, 3, seed);
      craters.push_back({(u - 0.5) * cfg.size_m, (v - 0.5) * cfg.size_m, cfg.size_m * (0.04 + 0.12 * s * s)});
    }
  }
  dem.height.forEach<float>([&](float& z, const int* pos) {
    const double x = dem.x0_m + pos[1] * cfg.cell_m, y = dem.y_max_m - pos[0] * cfg.cell_m;
    double h = 0;
    if (cfg.kind == "mountains") {
      // Ranges about 1.5 km apart with sharp crests, on a gently rolling base.
      const double w = 1500.0;
      h = cfg.relief_m * (ridged(x / w, y / w, 6, seed) + 0.25 * fbm(x / (3 * w), y / (3 * w), 3, seed));
    } else if (cfg.kind == "craters") {
      h = 0.03 * cfg.relief_m * fbm(x / 400, y / 400, 4, seed);
      for (const Crater& c : craters) {
        const double r = std::hypot(x - c.x, y - c.y) / c.radius;
        const double rim = cfg.relief_m * c.radius / (0.16 * cfg.size_m);
        if (r < 1)
          h += rim * (1.2 * r * r - 0.9);  // bowl below the plain, rising to the rim
        else
          h += rim * 0.3 * std::exp(-6 * (r - 1));  // ejecta falling away outside
      }
    } else {
      h = cfg.relief_m * fbm(x / 800, y / 800, 4, seed);
    }
    z = static_cast<float>(h);
  });
  dem.fingerprint();
  return Result<Dem>::success(std::move(dem));
}

}  // namespace planetary_perception::skyline
