// toolpoint_registration_bench: how fast intra-image SeqSLAM registers a 960 x 720 pair at the
// paper's parameters (Table 3), on one core and on all, against the paper's direct sum of absolute
// differences run in the same process; and the feature baselines and the robust default setting
// (rotation hypotheses, three passes) beside it, each also with the MIND representation.
#include <cstdio>

#include <opencv2/core/utility.hpp>

#include "bench_util.h"
#include "planetary_perception/common/cli.h"
#include "planetary_perception/toolpoint_servoing/registration.h"
#include "planetary_perception/world/closeup.h"

namespace pp = planetary_perception;
namespace tp = planetary_perception::toolpoint;

int main(int argc, char** argv) {
  int repeats = 20;
  bool skip_sad = false;
  pp::CommandLine cli(
      "toolpoint_registration_bench",
      "Times registrations of a synthetic 960 x 720 multimodal rock pair (the paper's Table 4 camera):\n"
      "SeqSLAM at the paper's parameters (one pass, FFT sums of squared differences) on 1 and 2\n"
      "threads, the paper's direct sum of absolute differences once as the baseline, the feature\n"
      "methods, and the default robust setting.");
  cli.option("repeats", repeats, "timed runs per setting (median reported)");
  cli.flag("skip-sad", skip_sad, "skip the slow direct SAD baseline");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  if (repeats < 1) return cli.fail("--repeats must be >= 1", 2);

  // A close-up pair at the same footprint: the arm camera 1.5 m away like the context camera.
  pp::world::CloseupConfig c;
  c.context_width = c.target_width = 960;
  c.context_height = c.target_height = 720;
  c.context_hfov_deg = c.target_hfov_deg = 54;
  c.target_distance_m = 1.45;
  c.target_rotation_deg = 3;
  c.target_modality = pp::world::Modality::kAlbedo;
  const auto pair = pp::world::renderCloseup(c);
  if (!pair) return cli.fail(pair.error(), 1);
  const tp::Similarity truth = tp::Similarity::fromAffine(pair->A_target_context).inverse();
  tp::RegistrationPrior prior;
  prior.query_to_reference = {truth.scale, 0, 0, 0};

  auto run = [&](const char* label, tp::RegistrationOptions o, int n) {
    const auto r = tp::makeRegistrar(o);
    std::vector<double> t;
    tp::Registration reg;
    for (int i = 0; i < n; ++i)
      t.push_back(pp::bench::seconds([&] { reg = r->registerImages(pair->target, pair->context, prior); }));
    const double err = reg.ok() ? tp::cornerError(reg.query_to_reference.matrix(), truth.matrix(), 960, 720) : NAN;
    const double s = pp::bench::median(t);
    std::printf("%-44s %9.1f ms %8.1f Hz  %-8s corner error %6.2f px, %d/%d inliers\n", label, 1e3 * s, 1 / s,
                tp::toString(reg.status), err, reg.inliers, reg.correspondences);
    return s;
  };
  tp::RegistrationOptions paper;
  paper.passes = 1;
  paper.max_reference_ratio = 1;
  paper.rotation_search_deg = 0;
  paper.seqslam.threads = 1;
  std::printf("960 x 720 pair, resized to 400 x 300; %d runs each\n", repeats);
  const double one = run("seqslam ssd/fft, paper parameters, 1 thread", paper, repeats);
  paper.seqslam.threads = 2;
  run("seqslam ssd/fft, paper parameters, 2 threads", paper, repeats);
  if (!skip_sad) {
    tp::RegistrationOptions sad = paper;
    sad.seqslam.difference = "sad";
    sad.seqslam.threads = 1;
    const double slow = run("seqslam direct sad (the paper's), 1 thread", sad, 1);
    std::printf("speed-up of the FFT path over direct SAD on one core: %.0fx\n", slow / one);
  }
  paper.seqslam.threads = 1;
  paper.seqslam.representation = "mind";
  const double mind = run("seqslam mind (8 channels), paper parameters, 1 thread", paper, repeats);
  std::printf("mind over intensity on one core: %.1fx the time\n", mind / one);
  tp::RegistrationOptions robust;
  robust.seqslam.threads = 1;
  run("seqslam default (3 rotations, 3 passes), 1 thread", robust, repeats);
  robust.seqslam.representation = "mind";
  run("seqslam default, mind, 1 thread", robust, repeats);
  for (const char* m : {"sift", "orb", "akaze"}) {
    tp::RegistrationOptions f;
    f.method = m;
    f.passes = 1;
    f.rotation_search_deg = 0;
    run((std::string(m) + ", one pass").c_str(), f, repeats);
  }
  return 0;
}
