// The four runs of Section IV.C on the 28 mm path, controller against MuJoCo.
// robust profile: every run completes (motion + 10 s hold) without fault, the
// switched runs cross the fold once, the tip stays on the line, and momentum
// conservation deflects the base far less than switching vibration suppression off.
// paper profile: the runs fail as docs/interpretation.md describes, and the failure
// is a clean fault (no NaN anywhere, zero torque after it).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "flexarm/sim/config.hpp"
#include "flexarm/sim/run.hpp"

namespace sim = flexarm::sim;

namespace {

sim::RunResult run(const std::string& fig, sim::Profile profile) {
  sim::SimConfig cfg = sim::make_config(profile);
  sim::apply_toml_file(cfg, sim::resolve_scenario_path(fig));
  cfg.plant = sim::PlantKind::kMujoco;
  return sim::run_scenario(cfg);
}

// Runs are deterministic and cost ~1 s each: compute each once per process.
const sim::RunResult& cached(const std::string& fig, sim::Profile profile) {
  static std::map<std::pair<std::string, int>, sim::RunResult> cache;
  const auto key = std::make_pair(fig, static_cast<int>(profile));
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, run(fig, profile)).first;
  return it->second;
}

bool all_finite(const sim::RunResult& r) {
  for (const auto& s : r.samples) {
    for (double v : {s.base_x_m, s.det_a, s.beta, s.com_vx_m_s, s.tip_x_m, s.tip_y_m, s.tau_Nm[0], s.tau_Nm[1],
                     s.tau_Nm[2], s.qd_rad_s[0], s.qd_rad_s[1], s.qd_rad_s[2]}) {
      if (!std::isfinite(v)) return false;
    }
  }
  return true;
}

class RobustRun : public ::testing::TestWithParam<const char*> {};

}  // namespace

TEST(ClosedLoop, MujocoPlantIsAvailable) { ASSERT_TRUE(sim::mujoco_available()); }

TEST_P(RobustRun, CompletesWithoutFaultAndTracksTheLine) {
  const auto& r = cached(GetParam(), sim::Profile::kRobust);
  ASSERT_TRUE(r.ok()) << r.error;
  const auto& s = r.summary;
  EXPECT_FALSE(s.fault.has_value()) << *s.fault;
  // The motion plus the 10 s hold was simulated.
  EXPECT_GE(s.simulated_s, s.motion_time_s + 10.0 - 2e-3);
  EXPECT_LT(s.max_tip_y_error_m, 1e-6);
  EXPECT_LT(s.final_tip_error_m, 1e-6);
  EXPECT_LT(std::abs(s.final_com_speed_m_s), 1e-5);
  EXPECT_TRUE(s.t_in_s.has_value());
  EXPECT_TRUE(all_finite(r));
}

INSTANTIATE_TEST_SUITE_P(Figs, RobustRun, ::testing::Values("fig3", "fig4", "fig6", "fig7", "fig7-com"));

TEST(ClosedLoop, SwitchedRunsCrossTheSingularityOnce) {
  EXPECT_EQ(cached("fig4", sim::Profile::kRobust).summary.det_a_sign_changes, 1);
  for (const char* fig : {"fig7", "fig7-com"}) {
    EXPECT_EQ(cached(fig, sim::Profile::kRobust).summary.det_a_sign_changes, 1) << fig;
    EXPECT_TRUE(cached(fig, sim::Profile::kRobust).summary.t_out_s.has_value()) << fig;
  }
}

// flexarm's extension (CoM anticipation, fig7-com) at least halves the Fig. 6 peak
// deflection; the paper's method alone (fig7) deflects less than Fig. 6, not half as much.
TEST(ClosedLoop, MomentumConservationAtLeastHalvesTheFig6Deflection) {
  const double fig6 = cached("fig6", sim::Profile::kRobust).summary.peak_base_deflection_m;
  const double com = cached("fig7-com", sim::Profile::kRobust).summary.peak_base_deflection_m;
  const double paper = cached("fig7", sim::Profile::kRobust).summary.peak_base_deflection_m;
  EXPECT_GT(fig6, 0.0);
  EXPECT_LT(com, 0.5 * fig6) << "fig7-com " << com << " m vs fig6 " << fig6 << " m";
  EXPECT_LT(paper, fig6) << "fig7 " << paper << " m vs fig6 " << fig6 << " m";
  EXPECT_LT(com, paper);
}

TEST(ClosedLoop, LowSpeedRunDeflectsLessThanHighSpeed) {
  EXPECT_LT(cached("fig4", sim::Profile::kRobust).summary.peak_base_deflection_m,
            cached("fig6", sim::Profile::kRobust).summary.peak_base_deflection_m);
}

// paper profile (every value as printed): a_max = 0.2 m/s^2 never fires before det A
// reaches ~0, beta = 1/det A is unclamped, and the joint torques diverge near the fold.
// The controller must end that cleanly: a fault message, finite signals, zero torque.
TEST(ClosedLoop, PaperProfileDivergesIntoACleanFault) {
  for (const char* fig : {"fig3", "fig4", "fig6", "fig7"}) {
    const auto& r = cached(fig, sim::Profile::kPaper);
    ASSERT_TRUE(r.ok()) << r.error;
    ASSERT_TRUE(r.summary.fault.has_value()) << fig;
    EXPECT_NE(r.summary.fault->find("torque limit"), std::string::npos) << *r.summary.fault;
    EXPECT_FALSE(r.summary.t_in_s.has_value()) << fig << ": entered on a_max";
    EXPECT_TRUE(all_finite(r)) << fig;
    ASSERT_FALSE(r.samples.empty());
    const auto& last = r.samples.back();
    EXPECT_EQ(last.tau_Nm[0], 0.0);
    EXPECT_EQ(last.tau_Nm[1], 0.0);
    EXPECT_EQ(last.tau_Nm[2], 0.0);
    // It fails before the end of the planned motion, near the fold.
    ASSERT_TRUE(r.summary.fault_time_s.has_value());
    EXPECT_LT(*r.summary.fault_time_s, r.summary.duration_s);
  }
}

namespace {

sim::RunResult run_with(const std::string& fig, const std::vector<std::string>& sets) {
  sim::SimConfig cfg = sim::make_config(sim::Profile::kRobust);
  sim::apply_toml_file(cfg, sim::resolve_scenario_path(fig));
  cfg.plant = sim::PlantKind::kMujoco;
  for (const std::string& s : sets) sim::apply_set(cfg, s);
  return sim::run_scenario(cfg);
}

// Largest |tau_a - tau_b| over the cycles with t < t_split (before) and t >= t_split (after).
std::pair<double, double> torque_difference(const sim::RunResult& a, const sim::RunResult& b, double t_split) {
  std::pair<double, double> d{0.0, 0.0};
  const std::size_t n = std::min(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < n; ++i) {
    double& m = a.samples[i].t_s < t_split ? d.first : d.second;
    for (int j = 0; j < 3; ++j) m = std::max(m, std::abs(a.samples[i].tau_Nm[j] - b.samples[i].tau_Nm[j]));
  }
  return d;
}

}  // namespace

// release_ramp shapes the CoM speed reference after the neighbourhood exit. With the
// anticipation released after the exit (anticipation_after_exit = release), two ramp
// lengths give the same torques up to t_out and different ones after it; before the
// parameter existed the anticipation branch also ran after the exit and the ramp had no
// effect on the anticipating run.
TEST(ClosedLoop, ReleaseRampShapesTheTorquesAfterTheExit) {
  const sim::RunResult a = run_with("fig7-com", {"anticipation_after_exit=release", "release_ramp=0"});
  const sim::RunResult b = run_with("fig7-com", {"anticipation_after_exit=release", "release_ramp=5"});
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_TRUE(a.summary.t_out_s.has_value());
  ASSERT_EQ(a.summary.t_out_s, b.summary.t_out_s);
  const auto [before, after] = torque_difference(a, b, *a.summary.t_out_s);
  EXPECT_EQ(before, 0.0);
  EXPECT_GT(after, 1e-6) << "release_ramp has no effect after the exit";
  // The paper's method (fig7: no anticipation) releases too.
  const sim::RunResult p0 = run_with("fig7", {"release_ramp=0"});
  const sim::RunResult p5 = run_with("fig7", {"release_ramp=5"});
  ASSERT_TRUE(p0.summary.t_out_s.has_value());
  EXPECT_GT(torque_difference(p0, p5, *p0.summary.t_out_s).second, 1e-6);
  // The extension as tuned (fig7-com: anticipate after the exit) does not use it.
  const sim::RunResult e0 = run_with("fig7-com", {"release_ramp=0"});
  EXPECT_EQ(torque_difference(e0, cached("fig7-com", sim::Profile::kRobust), 1e9).first, 0.0);
}

// The paper's method needs the passage speed (interpretation.md 2.8): with its own
// sample-and-hold v_cx_bar = v_cx(t_in) (~0 without anticipation) the tip reverses inside the
// neighbourhood and the run ends on the torque limit after the exit.
TEST(ClosedLoop, PaperMethodWithSampledHoldFaultsAfterTheFold) {
  const sim::RunResult r = run_with("fig7", {"hold_speed=sampled"});
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_TRUE(r.summary.fault.has_value());
  EXPECT_NE(r.summary.fault->find("torque limit"), std::string::npos) << *r.summary.fault;
  ASSERT_TRUE(r.summary.t_out_s.has_value());
  EXPECT_GT(*r.summary.fault_time_s, *r.summary.t_out_s);
  EXPECT_FALSE(cached("fig7", sim::Profile::kRobust).summary.fault.has_value());
}
