// toolpoint_registration_eval: success rate and error of each registration method, by category,
// on real multimodal pairs (VIS-NIR, SRIF) or synthetic close-up rock pairs (the paper's Table 2).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "planetary_perception/common/cli.h"
#include "planetary_perception/toolpoint_servoing/registration.h"
#include "planetary_perception/world/closeup.h"
#include "planetary_perception/world/noise.h"

namespace fs = std::filesystem;
namespace pp = planetary_perception;
namespace tp = planetary_perception::toolpoint;

namespace {

struct Pair {
  std::string name, category;
  cv::Mat query, reference;
  Eigen::Matrix<double, 2, 3> truth;  // query -> reference
};

// Every number in a text file: the datasets write their 2x3 affines as plain or numpy text.
std::vector<double> numbers(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  static const std::regex number(R"([-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)");
  std::vector<double> out;
  for (auto it = std::sregex_iterator(s.begin(), s.end(), number); it != std::sregex_iterator(); ++it)
    out.push_back(std::stod(it->str()));
  return out;
}

bool affine(const fs::path& file, Eigen::Matrix<double, 2, 3>* A) {
  const std::vector<double> v = numbers(file);
  if (v.size() != 6) return false;
  *A << v[0], v[1], v[2], v[3], v[4], v[5];
  return true;
}

std::vector<fs::path> sorted(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// VIS-NIR: <scene>/NNNN_rgb.jpg registered onto NNNN_nir.jpg by the 2x3 affine of NNNN_nir(_pa).txt.
std::string loadVisNir(const fs::path& root, int limit, std::vector<Pair>* pairs) {
  for (const fs::path& scene : sorted(root)) {
    if (!fs::is_directory(scene)) continue;
    int n = 0;
    for (const fs::path& f : sorted(scene)) {
      const std::string name = f.filename().string();
      if (name.size() < 8 || name.substr(name.size() - 8) != "_rgb.jpg" || (limit > 0 && n >= limit)) continue;
      const std::string stem = (scene / name.substr(0, name.size() - 8)).string();
      Pair p{scene.filename().string() + "/" + name.substr(0, 4),
             "vis-nir " + scene.filename().string(),
             cv::imread(f.string(), cv::IMREAD_COLOR),
             cv::imread(stem + "_nir.jpg", cv::IMREAD_GRAYSCALE),
             {}};
      // The README says NNNN_nir_pa.txt holds the affine, but the copies here keep it in NNNN_nir.txt.
      if (p.query.empty() || p.reference.empty() ||
          !(affine(stem + "_nir.txt", &p.truth) || affine(stem + "_nir_pa.txt", &p.truth)))
        return "cannot read the pair " + stem;
      pairs->push_back(std::move(p));
      ++n;
    }
  }
  return pairs->empty() ? "no NNNN_rgb.jpg pairs under " + root.string() : "";
}

// SRIF: <set>/pairN_1.jpg registered onto pairN_2.jpg by gt_N.txt.
std::string loadSrif(const fs::path& root, int limit, std::vector<Pair>* pairs) {
  for (const fs::path& set : sorted(root)) {
    if (!fs::is_directory(set)) continue;
    for (int i = 1; limit <= 0 || i <= limit; ++i) {
      const fs::path a = set / ("pair" + std::to_string(i) + "_1.jpg");
      if (!fs::exists(a)) break;
      Pair p{set.filename().string() + "/" + std::to_string(i),
             "srif " + set.filename().string(),
             cv::imread(a.string(), cv::IMREAD_COLOR),
             cv::imread((set / ("pair" + std::to_string(i) + "_2.jpg")).string(), cv::IMREAD_COLOR),
             {}};
      if (p.query.empty() || p.reference.empty() || !affine(set / ("gt_" + std::to_string(i) + ".txt"), &p.truth))
        return "cannot read pair " + std::to_string(i) + " of " + set.string();
      pairs->push_back(std::move(p));
    }
  }
  return pairs->empty() ? "no pairN_1.jpg pairs under " + root.string() : "";
}

// Synthetic close-ups: the arm camera's view (query) onto the context view (reference), by
// (modality, light, translation) category as in the paper's Table 2; all have a scale difference.
std::string renderSynthetic(int per_category, int seed, std::vector<Pair>* pairs) {
  for (int multimodal = 0; multimodal < 2; ++multimodal)
    for (int light = 0; light < 2; ++light)
      for (int translation = 0; translation < 2; ++translation)
        for (int i = 0; i < per_category; ++i) {
          const int pair_seed = seed + 1000 * (4 * multimodal + 2 * light + translation) + i;
          pp::world::Rng rng(pp::world::mix64(static_cast<std::uint64_t>(pair_seed)));
          pp::world::CloseupConfig c;
          c.seed = static_cast<std::uint64_t>(pair_seed);
          c.target_distance_m = rng.uniform(0.25, 0.6);
          c.target_rotation_deg = rng.uniform(-20.0, 20.0);
          c.target_offset_x_m = translation ? rng.uniform(-0.08, 0.08) : 0.0;
          c.target_offset_y_m = translation ? rng.uniform(-0.06, 0.06) : 0.0;
          c.target_sun_azimuth_deg =
              light ? c.context_sun_azimuth_deg + rng.uniform(90.0, 270.0) : c.context_sun_azimuth_deg;
          c.target_sun_elevation_deg = light ? rng.uniform(20.0, 70.0) : c.context_sun_elevation_deg;
          c.target_modality = multimodal ? pp::world::Modality::kAlbedo : pp::world::Modality::kVisible;
          const auto rendered = pp::world::renderCloseup(c);
          if (!rendered) return rendered.error();
          // Registered the other way round: the arm view is the query.
          const tp::Similarity context_to_target = tp::Similarity::fromAffine(rendered->A_target_context);
          char category[64];
          std::snprintf(category, sizeof category, "synthetic %s, %s light, %s",
                        multimodal ? "multimodal" : "same mode", light ? "changed" : "same",
                        translation ? "translation" : "no translation");
          pairs->push_back({std::to_string(pair_seed), category, rendered->target, rendered->context,
                            context_to_target.inverse().matrix()});
        }
  return "";
}

struct Tally {
  int n = 0, success = 0, accepted = 0;
  std::vector<double> errors;  // corner errors of accepted registrations
  double seconds = 0;
};

// A grouped bar chart of the success rates, one group per category: the table as a picture.
void writeChart(const std::string& file, const std::map<std::string, std::map<std::string, Tally>>& tallies) {
  std::vector<std::string> methods;
  for (const auto& [cat, by_method] : tallies)
    for (const auto& [m, t] : by_method)
      if (std::find(methods.begin(), methods.end(), m) == methods.end()) methods.push_back(m);
  const char* colours[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02"};
  const int bar = 14, gap = 16, left = 330, row = bar * static_cast<int>(methods.size()) + gap;
  const int height = 40 + row * static_cast<int>(tallies.size()) + 30, width = left + 420;
  std::ofstream svg(file);
  svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << height
      << "' font-family='sans-serif' font-size='12'>\n<rect width='100%' height='100%' fill='white'/>\n";
  for (size_t m = 0; m < methods.size(); ++m)
    svg << "<rect x='" << left + 90 * m << "' y='8' width='12' height='12' fill='" << colours[m % 6] << "'/><text x='"
        << left + 90 * m + 16 << "' y='19'>" << methods[m] << "</text>\n";
  int y = 40;
  for (const auto& [cat, by_method] : tallies) {
    svg << "<text x='" << left - 8 << "' y='" << y + row / 2 << "' text-anchor='end'>" << cat << "</text>\n";
    for (size_t m = 0; m < methods.size(); ++m) {
      const auto it = by_method.find(methods[m]);
      const double rate = it == by_method.end() ? 0 : 100.0 * it->second.success / it->second.n;
      svg << "<rect x='" << left << "' y='" << y + bar * m << "' width='" << 4 * rate << "' height='" << bar - 2
          << "' fill='" << colours[m % 6] << "'/><text x='" << left + 4 * rate + 4 << "' y='" << y + bar * m + 10
          << "' font-size='10'>" << static_cast<int>(std::lround(rate)) << " %</text>\n";
    }
    y += row;
  }
  svg << "<line x1='" << left << "' y1='36' x2='" << left << "' y2='" << y << "' stroke='black'/>\n";
  svg << "<text x='" << left + 200 << "' y='" << y + 20
      << "' text-anchor='middle'>success rate (400 px = 100 %)</text>\n</svg>\n";
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string vis_nir, srif, out, prior_mode = "noisy", methods_csv = "seqslam,sift,orb,akaze";
  int synthetic = 0, limit = 0, seed = 1, threads = 1;
  double success_px = 10, prior_rotation_deg = 5, prior_scale = 0.05, prior_translation_px = 20;
  std::string difference = "ssd";
  pp::CommandLine cli("toolpoint_registration_eval",
                      "Registers multimodal image pairs with each method (intra-image SeqSLAM, SIFT, ORB, AKAZE; all\n"
                      "with MSAC and the paper's match criteria) and reports, by category, the success rate (the\n"
                      "registration passes the criteria and maps the query's corners within --success-px of the\n"
                      "ground truth) and the corner error. The prior gives what the toolpoint case knows beforehand:\n"
                      "--prior noisy: the true scale and rotation with errors of up to --prior-scale and\n"
                      "--prior-rotation-deg, and the translation within --prior-translation-px; --prior none: unit\n"
                      "scale, no rotation, translation unknown (the paper's zero-rotation assumption).");
  cli.option("vis-nir", vis_nir,
             "VIS-NIR registration folder (scene folders of NNNN_rgb.jpg / NNNN_nir.jpg / NNNN_nir_pa.txt)");
  cli.option("srif", srif, "SRIF folder (sets of pairN_1.jpg / pairN_2.jpg / gt_N.txt)");
  cli.option("synthetic", synthetic, "synthetic close-up pairs per category (8 categories), 0 = none");
  cli.option("limit", limit, "at most this many pairs per scene / set, 0 = all");
  cli.option("methods", methods_csv, "comma-separated methods");
  cli.option("prior", prior_mode, "noisy or none");
  cli.option("prior-rotation-deg", prior_rotation_deg, "largest rotation error of the noisy prior");
  cli.option("prior-scale", prior_scale, "largest relative scale error of the noisy prior");
  cli.option("prior-translation-px", prior_translation_px,
             "largest translation error of the noisy prior (full-res px)");
  cli.option("success-px", success_px, "largest corner error of a success (full-res px of the reference)");
  cli.option("difference", difference, "SeqSLAM difference: ssd (fast, exact) or sad (the paper's, slow)");
  cli.option("threads", threads, "SeqSLAM threads (0 = all cores)");
  bool contrast_invariant = false;
  int step = 20, passes = 3;
  double rotation_search_deg = 4;
  std::string representation = "intensity";
  double msac_px = 3;
  int max_dimension = 400;
  double crop = 2;
  int min_inliers = 6;
  cli.option("min-inliers", min_inliers, "MSAC inliers a registration needs");
  cli.option("crop", crop, "reference cropped to this many query footprints around the prior (0 = whole)");
  cli.option("max-dimension", max_dimension, "larger image's largest side after resizing (the paper: 400)");
  cli.option("msac-px", msac_px, "MSAC inlier threshold [px of the resized images]");
  cli.option("representation", representation, "SeqSLAM image representation: intensity (the paper), gradient or mind");
  cli.option("rotation-search-deg", rotation_search_deg,
             "first pass tries the prior rotation +- multiples of 4 deg up to this");
  cli.flag("contrast-invariant", contrast_invariant, "SeqSLAM also matches reversed contrast");
  cli.option("trajectory-step", step, "SeqSLAM trajectory start spacing [px] (the paper: 20)");
  cli.option("passes", passes, "registration passes (1: the paper; more: again with the estimate so far as the prior)");
  cli.option("seed", seed, "seed of the priors and synthetic pairs");
  cli.option("out", out, "folder for results.csv (optional)");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (prior_mode != "noisy" && prior_mode != "none") return cli.fail("--prior must be noisy or none", 2);
  if (vis_nir.empty() && srif.empty() && synthetic <= 0)
    return cli.fail("give --vis-nir, --srif and/or --synthetic N", 2);

  std::vector<Pair> pairs;
  for (const auto& [dir, loader] : {std::pair{vis_nir, &loadVisNir}, std::pair{srif, &loadSrif}}) {
    if (dir.empty()) continue;
    if (!fs::is_directory(dir)) return cli.fail(dir + " is not a folder", 1);
    if (const std::string why = loader(dir, limit, &pairs); !why.empty()) return cli.fail(why, 1);
  }
  if (synthetic > 0)
    if (const std::string why = renderSynthetic(synthetic, seed, &pairs); !why.empty()) return cli.fail(why, 1);

  std::vector<std::unique_ptr<tp::Registrar>> registrars;
  std::stringstream list(methods_csv);
  for (std::string m; std::getline(list, m, ',');) {
    tp::RegistrationOptions o;
    o.method = m;
    o.seqslam.difference = difference;
    o.seqslam.threads = threads;
    o.seqslam.contrast_invariant = contrast_invariant;
    o.seqslam.trajectory_step = step;
    o.passes = passes;
    o.rotation_search_deg = rotation_search_deg;
    o.seqslam.representation = representation;
    o.msac.threshold_px = msac_px;
    o.max_dimension_px = max_dimension;
    o.reference_crop_factor = crop;
    o.criteria.min_inliers = min_inliers;
    std::string why;
    auto r = tp::makeRegistrar(o, &why);
    if (!r) return cli.fail(why, 2);
    registrars.push_back(std::move(r));
  }

  std::ofstream csv;
  if (!out.empty()) {
    fs::create_directories(out);
    csv.open(out + "/results.csv");
    csv << "pair,category,method,status,corner_error_px,success,seconds,correspondences,inliers,message\n";
  }
  std::map<std::string, std::map<std::string, Tally>> tallies;  // category -> method
  std::mt19937_64 rng(static_cast<std::uint64_t>(seed));
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (const Pair& p : pairs) {
    const tp::Similarity truth = tp::Similarity::fromAffine(p.truth);
    tp::RegistrationPrior prior;
    if (prior_mode == "noisy") {
      prior.query_to_reference = truth;
      prior.query_to_reference.scale *= 1 + prior_scale * unit(rng);
      prior.query_to_reference.rotation_rad += prior_rotation_deg * M_PI / 180 * unit(rng);
      // Keep the query centre where the truth puts it, up to the translation error.
      const cv::Point2d c(0.5 * (p.query.cols - 1), 0.5 * (p.query.rows - 1));
      const cv::Point2d want =
          truth.apply(c) + cv::Point2d(prior_translation_px * unit(rng), prior_translation_px * unit(rng));
      const cv::Point2d got = prior.query_to_reference.apply(c);
      prior.query_to_reference.tx += want.x - got.x;
      prior.query_to_reference.ty += want.y - got.y;
      prior.translation_known = true;
    }
    for (const auto& r : registrars) {
      const tp::Registration reg = r->registerImages(p.query, p.reference, prior);
      const double error =
          reg.ok() ? tp::cornerError(reg.query_to_reference.matrix(), p.truth, p.query.cols, p.query.rows) : NAN;
      const bool success = reg.ok() && error <= success_px;
      for (const std::string& cat : {p.category, std::string("all")}) {
        Tally& t = tallies[cat][r->name()];
        ++t.n;
        t.success += success;
        t.accepted += reg.ok();
        if (reg.ok()) t.errors.push_back(error);
        t.seconds += reg.seconds;
      }
      if (csv)
        csv << p.name << ',' << p.category << ',' << r->name() << ',' << tp::toString(reg.status) << ',' << error << ','
            << success << ',' << reg.seconds << ',' << reg.correspondences << ',' << reg.inliers << ",\"" << reg.message
            << "\"\n";
    }
  }
  std::printf("%-48s %-8s %5s %9s %9s %11s %9s\n", "category", "method", "pairs", "success", "accepted", "median err",
              "time");
  for (const auto& [cat, methods] : tallies)
    for (const auto& [name, t] : methods)
      std::printf("%-48s %-8s %5d %8.1f%% %8.1f%% %9.2f px %7.1f ms\n", cat.c_str(), name.c_str(), t.n,
                  100.0 * t.success / t.n, 100.0 * t.accepted / t.n, median(t.errors), 1e3 * t.seconds / t.n);
  if (!out.empty()) {
    writeChart(out + "/success.svg", tallies);
    std::printf("wrote %s/results.csv and %s/success.svg\n", out.c_str(), out.c_str());
  }
  return 0;
}
