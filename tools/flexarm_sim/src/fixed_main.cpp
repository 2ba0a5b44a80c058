// flexarm-fixed: the figures of docs/fixed-point.md.
//   flexarm-fixed ranges     the range table: every named quantity over the four runs and
//                            the path-length sweep, its format, headroom and resolution
//   flexarm-fixed accuracy   fixed-point torques against double, open loop, per run
// Both replay closed-loop double runs (MuJoCo plant) through the controller in another
// scalar family (flexarm/sim/replay.hpp). Exit 0, or 1 if a format has less than 2x
// headroom (ranges) or the fixed-point law faulted (accuracy); 2 on bad usage.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "flexarm/sim/config.hpp"
#include "flexarm/sim/replay.hpp"

namespace {

// The path-length sweep of docs/results.md, at both durations of Sec. IV.C:
// tools/make-results.sh: flexarm-sim sweep --lengths 0.016:0.012:0.2 --durations 3.5,9
const std::vector<double> kSweepLengthsMm{16, 28, 40, 52, 64, 76, 88, 100, 112, 124, 136, 148, 160, 172, 184, 196};
const std::vector<double> kSweepDurationsS{3.5, 9.0};

int ranges() {
  const auto runs = flexarm::sim::sizing_runs(kSweepLengthsMm, kSweepDurationsS);
  const auto rows = flexarm::sim::measure_ranges(runs);
  std::printf("| quantity | unit | max abs | min nonzero | 1st pct | format | range | headroom | LSB / 1st pct |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  int bad = 0;
  for (const auto& r : rows) {
    const bool low = !r.exempt() && r.headroom() < 2.0;
    bad += low ? 1 : 0;
    std::printf("| %s | %s | %.3g | %.3g | %.3g | Q%d.%d | %.3g | %.2f%s | %.2g |\n", r.name.c_str(), r.unit.c_str(),
                r.max_abs, r.min_abs_nonzero, r.p01_abs, 31 + r.fixed_exp, -r.fixed_exp, r.range(), r.headroom(),
                r.exempt() ? " (clamped)" : (low ? " (LOW)" : ""), r.p01_abs > 0 ? r.lsb() / r.p01_abs : 0.0);
  }
  std::printf("\n%zu runs (fig3, fig4, fig6, fig7-com and the sweep), %zu quantities, %d below 2x headroom\n",
              runs.size(), rows.size(), bad);
  return bad == 0 ? 0 : 1;
}

int accuracy() {
  std::vector<std::string> names;
  const auto runs = flexarm::sim::sizing_runs({}, {}, &names);
  std::printf(
      "| run | state | steps | away from the fold (|det A| > 2e-5) | within 1 LSB (1e-5 Nm) | max diff away | max diff "
      "near | fault |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  int faults = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    for (const bool sync : {true, false}) {
      const auto a = flexarm::sim::replay_accuracy_fixed(runs[i].first, runs[i].second, sync, names[i]);
      faults += a.fault ? 1 : 0;
      std::printf("| %s | %s | %ld | %ld | %.3f %% | %.3g Nm | %.3g Nm | %s |\n", a.run.c_str(),
                  sync ? "double's" : "own", a.steps, a.far_steps, 100.0 * a.far_fraction(), a.max_far_Nm,
                  a.max_near_Nm, a.fault ? a.fault->c_str() : "none");
    }
  }
  return faults == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 || (std::strcmp(argv[1], "ranges") != 0 && std::strcmp(argv[1], "accuracy") != 0)) {
    std::fprintf(stderr, "usage: flexarm-fixed ranges|accuracy\n");
    return 2;
  }
  try {
    return std::strcmp(argv[1], "ranges") == 0 ? ranges() : accuracy();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-fixed: %s\n", e.what());
    return 2;
  }
}
