// The four runs of Section IV.C on the 28 mm path, controller against MuJoCo.
// robust profile: every run completes (motion + 10 s hold) without fault, the
// switched runs cross the fold once, the tip stays on the line, and momentum
// conservation deflects the base far less than switching vibration suppression off.
// paper profile: the runs fail as docs/interpretation.md describes, and the failure
// is a clean fault (no NaN anywhere, zero torque after it).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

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

INSTANTIATE_TEST_SUITE_P(Figs, RobustRun, ::testing::Values("fig3", "fig4", "fig6", "fig7"));

TEST(ClosedLoop, SwitchedRunsCrossTheSingularityOnce) {
  EXPECT_EQ(cached("fig4", sim::Profile::kRobust).summary.det_a_sign_changes, 1);
  EXPECT_EQ(cached("fig7", sim::Profile::kRobust).summary.det_a_sign_changes, 1);
  EXPECT_TRUE(cached("fig7", sim::Profile::kRobust).summary.t_out_s.has_value());
}

TEST(ClosedLoop, MomentumConservationAtLeastHalvesTheFig6Deflection) {
  const double fig6 = cached("fig6", sim::Profile::kRobust).summary.peak_base_deflection_m;
  const double fig7 = cached("fig7", sim::Profile::kRobust).summary.peak_base_deflection_m;
  EXPECT_GT(fig6, 0.0);
  EXPECT_LT(fig7, 0.5 * fig6) << "fig7 " << fig7 << " m vs fig6 " << fig6 << " m";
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
