// The fold planner (issue 13, docs/interpretation.md 3.5) against the MuJoCo plant: on
// 16, 28, 50, 100 and 200 mm at T = 3.5 s (and 28 mm at 9 s) every fold the run meets
// is crossed cleanly (one det A sign change inside each neighbourhood, none outside, no
// fault) with at most half the peak base deflection of the vs_off run of the same
// length. The planner plans on the controller's own model, the check runs on MuJoCo.
// Plus the planner's pure verdict on synthetic summaries.
#include <gtest/gtest.h>

#include <string>

#include "flexarm/sim/config.hpp"
#include "flexarm/sim/fold_planner.hpp"
#include "flexarm/sim/run.hpp"

namespace sim = flexarm::sim;

namespace {

sim::SimConfig config(const std::string& scenario, double length_m, double duration_s) {
  sim::SimConfig cfg = sim::make_config(sim::Profile::kRobust);
  sim::apply_toml_file(cfg, sim::resolve_scenario_path(scenario));
  cfg.plant = sim::PlantKind::kMujoco;
  cfg.record_timeseries = false;
  cfg.scenario.path_length_m = length_m;
  cfg.scenario.duration_s = duration_s;
  return cfg;
}

sim::Summary interval_summary(std::initializer_list<int> inside, int outside, int after_last_exit) {
  sim::Summary s;
  double t = 1.0;
  for (int n : inside) {
    s.neighbourhood.push_back({t, t + 0.5, n});
    t += 1.0;
  }
  s.sign_changes_outside = outside;
  s.sign_changes_after_last_exit = after_last_exit;
  s.peak_base_deflection_m = 1e-6;
  return s;
}

struct Case {
  double length_m;
  double duration_s;
};

class FoldPlannerRun : public ::testing::TestWithParam<Case> {};

}  // namespace

TEST(FoldPlanner, VerdictCountsCrossingsPerNeighbourhood) {
  EXPECT_TRUE(sim::judge_fold_run(interval_summary({1}, 0, 0), 1).complete);
  EXPECT_TRUE(sim::judge_fold_run(interval_summary({1, 1}, 0, 0), 2).complete);
  // A further fold after the last planned exit: admissible, not complete (plan on).
  const sim::FoldVerdict next = sim::judge_fold_run(interval_summary({1}, 1, 1), 1);
  EXPECT_TRUE(next.admissible);
  EXPECT_FALSE(next.complete);
  // Crossed twice inside, or not at all, or outside before the last exit: rejected.
  EXPECT_FALSE(sim::judge_fold_run(interval_summary({2}, 0, 0), 1).admissible);
  EXPECT_FALSE(sim::judge_fold_run(interval_summary({0}, 0, 0), 1).admissible);
  EXPECT_FALSE(sim::judge_fold_run(interval_summary({1, 1}, 1, 0), 2).admissible);
  // The planned fold never entered (avoided): rejected.
  EXPECT_FALSE(sim::judge_fold_run(interval_summary({1}, 0, 0), 2).admissible);
  sim::Summary faulted = interval_summary({1}, 0, 0);
  faulted.fault = "torque limit exceeded";
  EXPECT_FALSE(sim::judge_fold_run(faulted, 1).admissible);
  EXPECT_FALSE(faulted.crossed_every_fold_cleanly());
  EXPECT_TRUE(interval_summary({1, 1}, 0, 0).crossed_every_fold_cleanly());
  EXPECT_FALSE(interval_summary({}, 0, 0).crossed_every_fold_cleanly());
}

TEST_P(FoldPlannerRun, CrossesEveryFoldCleanlyWithAtMostHalfTheVsOffDeflection) {
  const Case c = GetParam();
  sim::SimConfig cfg = config("fold-planner", c.length_m, c.duration_s);
  sim::FoldPlanResult plan;
  const sim::SimConfig planned = sim::with_fold_plan(cfg, &plan);
  ASSERT_TRUE(plan.complete) << "the planner found no plan crossing every fold on the model";
  ASSERT_GE(plan.plan.folds, 1U);
  const sim::RunResult r = sim::run_scenario(planned);
  ASSERT_TRUE(r.ok()) << r.error;
  const sim::Summary& s = r.summary;
  EXPECT_FALSE(s.fault.has_value()) << *s.fault;
  ASSERT_EQ(s.neighbourhood.size(), plan.plan.folds);
  for (const sim::Interval& iv : s.neighbourhood) EXPECT_EQ(iv.sign_changes, 1) << "neighbourhood at " << iv.t_in_s;
  EXPECT_EQ(s.sign_changes_outside, 0);
  EXPECT_TRUE(s.crossed_every_fold_cleanly());
  EXPECT_GE(s.simulated_s, s.motion_time_s + cfg.hold_s - 2e-3);

  sim::SimConfig base = config("fig6", c.length_m, c.duration_s);  // vs_off, same length and speed
  const sim::RunResult b = sim::run_scenario(base);
  ASSERT_TRUE(b.ok()) << b.error;
  EXPECT_LE(s.peak_base_deflection_m, 0.5 * b.summary.peak_base_deflection_m)
      << "fold planner " << s.peak_base_deflection_m << " m, vs_off " << b.summary.peak_base_deflection_m << " m";
}

INSTANTIATE_TEST_SUITE_P(PathFamily, FoldPlannerRun,
                         ::testing::Values(Case{0.016, 3.5}, Case{0.028, 3.5}, Case{0.05, 3.5}, Case{0.1, 3.5},
                                           Case{0.2, 3.5}, Case{0.028, 9.0}));
