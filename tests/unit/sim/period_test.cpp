// One period, everywhere (issue 12): sim.control_period_s = 2 ms changes the ideal loop's
// step and, with --transport canopen, the controller's SYNC period and the emulated
// plant's physics step per SYNC (the estimator's follows in fw::Cycle: cycle_test.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "flexarm/sim/config.hpp"
#include "flexarm/sim/run.hpp"
#if FLEXARM_TEST_HAVE_CANOPEN
#include "flexarm/ctl/ctl_loop.hpp"
#include "flexarm/sim/canopen_run.hpp"
#endif

namespace flexarm::sim {
namespace {

SimConfig short_fig7(const char* period) {
  SimConfig c = make_config(Profile::kRobust);
  apply_toml_file(c, resolve_scenario_path("fig7"));
  apply_set(c, "scenario.duration_s=0.3");
  apply_set(c, "scenario.path_length_m=0.002");  // 28 mm in 0.3 s would hit the torque limit
  apply_set(c, "scenario.hold_s=0.1");
  if (period != nullptr) apply_set(c, std::string("sim.control_period_s=") + period);
  return c;
}

struct PlantRow {
  unsigned long long k = 0;
  double t_s = 0.0;
};

template <class Rows> void expect_spacing(const Rows& rows, double dt_s) {
  ASSERT_GT(rows.size(), 10U);
  for (std::size_t k = 1; k < rows.size(); ++k) {
    ASSERT_NEAR(rows[k].t_s - rows[k - 1].t_s, dt_s, 1e-9) << "row " << k;
  }
}

TEST(Period, DefaultIsTheProtocolPeriod) {
  const SimConfig c = short_fig7(nullptr);
  EXPECT_EQ(c.control_period_s, hal::canopen::kCyclePeriod_s);
  EXPECT_EQ(control_period_ns(c), hal::canopen::kCyclePeriod_ns);
}

TEST(Period, IdealLoopStepsTwoMilliseconds) {
  const SimConfig c = short_fig7("0.002");
  EXPECT_EQ(control_period_ns(c), 2'000'000U);
  const RunResult r = run_scenario(c);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_FALSE(r.summary.fault.has_value()) << *r.summary.fault;
  expect_spacing(r.samples, 2e-3);
  const RunResult r1 = run_scenario(short_fig7(nullptr));
  ASSERT_TRUE(r1.ok()) << r1.error;
  EXPECT_NEAR(static_cast<double>(r1.samples.size()) / static_cast<double>(r.samples.size()), 2.0, 0.05);
}

TEST(Period, RejectsAPeriodThatIsNotWholeMicroseconds) {
  SimConfig c = make_config(Profile::kRobust);
  EXPECT_THROW(apply_set(c, "sim.control_period_s=0.0010005"), ConfigError);
  EXPECT_THROW(apply_set(c, "sim.control_period_s=0"), ConfigError);
  EXPECT_EQ(c.control_period_s, hal::canopen::kCyclePeriod_s);
}

#if FLEXARM_TEST_HAVE_CANOPEN
TEST(Period, CanopenSyncAndPlantFollowTwoMilliseconds) {
  if (!mujoco_available()) GTEST_SKIP() << "MuJoCo plant not built in";
  SimConfig c = short_fig7("0.002");
  CanopenOptions opt;
  opt.truth_csv = ::testing::TempDir() + "period_2ms_truth.csv";
  const CanopenResult r = run_canopen(c, opt);
  ASSERT_TRUE(r.run.ok()) << r.run.error;
  EXPECT_FALSE(r.run.summary.fault.has_value()) << *r.run.summary.fault;
  expect_spacing(r.run.samples, 2e-3);  // controller time: one SYNC per 2 ms
  // Plant time (the truth CSV's t_s, k = SYNCs): 2 ms of physics per SYNC.
  std::ifstream in(opt.truth_csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  ASSERT_EQ(line.rfind("k,t_s,", 0), 0U) << line;
  std::vector<PlantRow> plant;
  while (std::getline(in, line)) {
    PlantRow row;
    ASSERT_EQ(std::sscanf(line.c_str(), "%llu,%lf", &row.k, &row.t_s), 2) << line;
    plant.push_back(row);
  }
  expect_spacing(plant, 2e-3);
  // Lock-step: the plant got exactly one SYNC per controller cycle.
  EXPECT_EQ(r.syncs, r.cycles);
}

// flexarm-ctl writes the law's torque limit as the drives' 0x6072 (one source).
TEST(TorqueLimit, CtlStartupWritesTheLawsLimitAsMaxTorque) {
  SimConfig c = make_config(Profile::kRobust);
  EXPECT_EQ(ctl::startup_params(c).max_torque_permille, 30000);
  apply_set(c, "torque_limit=0.2");
  EXPECT_EQ(ctl::startup_params(c).max_torque_permille, 20000);
}
#endif

}  // namespace
}  // namespace flexarm::sim
