// flexarm-sim --transport canopen: flexarm-ctl's CANopen controller loop against the
// emulated drives and gauge (EmulatedBus) in one process. Completes, crosses once, is
// deterministic, and stays close to the ideal-transport run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "flexarm/sim/canopen_run.hpp"
#include "flexarm/sim/recorder.hpp"
#include "flexarm/sim/run.hpp"

namespace flexarm::sim {
namespace {

SimConfig fig7_short() {
  SimConfig c = make_config(Profile::kRobust);
  apply_toml_file(c, resolve_scenario_path("fig7-com"));
  c.hold_s = 0.3;  // the full 3.5 s motion (the crossing is at 2.5-3.1 s), short hold
  c.plant = PlantKind::kMujoco;
  c.transport.kind = TransportKind::kCanopen;
  return c;
}

std::string csv_of(const RunResult& r) {
  std::ostringstream os;
  write_csv(os, r.samples);
  return os.str();
}

class CanopenRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!mujoco_available()) return;
    a_ = new CanopenResult(run_canopen(fig7_short()));
  }
  static void TearDownTestSuite() {
    delete a_;
    a_ = nullptr;
  }
  void SetUp() override {
    if (!mujoco_available()) GTEST_SKIP() << "MuJoCo plant not built in";
    ASSERT_NE(a_, nullptr);
    ASSERT_TRUE(a_->run.ok()) << a_->run.error;
  }
  static CanopenResult* a_;
};
CanopenResult* CanopenRun::a_ = nullptr;

TEST_F(CanopenRun, CompletesWithoutFaultAndCrossesOnce) {
  const Summary& s = a_->run.summary;
  EXPECT_FALSE(s.fault.has_value()) << *s.fault;
  EXPECT_EQ(s.transport, "canopen");
  EXPECT_EQ(s.det_a_sign_changes, 1);
  EXPECT_TRUE(s.crossed_cleanly());
  ASSERT_TRUE(s.t_in_s.has_value());
  ASSERT_TRUE(s.t_out_s.has_value());
  EXPECT_EQ(a_->incomplete_cycles, 0U);
  EXPECT_EQ(a_->overruns, 0U);
  ASSERT_EQ(a_->run.samples.size(), static_cast<std::size_t>(s.cycles));
  EXPECT_EQ(a_->run.samples.size(), a_->run_cycles);
  EXPECT_EQ(a_->truth.size(), a_->run.samples.size());
  EXPECT_NEAR(a_->run.samples.back().t_s, s.motion_time_s + 0.3, 1.5e-3);
  // One-period actuation delay: the torque applied in cycle k is cycle k-1's command.
  for (std::size_t k = 1; k < a_->run.samples.size(); ++k) {
    ASSERT_EQ(a_->run.samples[k].tau_applied_Nm, a_->run.samples[k - 1].tau_Nm) << k;
  }
}

TEST_F(CanopenRun, DeterministicBitIdentical) {
  const CanopenResult b = run_canopen(fig7_short());
  ASSERT_TRUE(b.run.ok()) << b.run.error;
  EXPECT_EQ(csv_of(a_->run), csv_of(b.run));
  EXPECT_EQ(a_->cycles, b.cycles);
  EXPECT_EQ(a_->run_start_sync, b.run_start_sync);
  ASSERT_EQ(a_->truth.size(), b.truth.size());
  for (std::size_t k = 0; k < b.truth.size(); ++k) ASSERT_EQ(a_->truth[k].base_x_m, b.truth[k].base_x_m) << k;
}

TEST_F(CanopenRun, EstimateTracksThePlantTruth) {
  // The recorded base state is the estimator's (gauge, 1 nm LSB); the plant's truth at the
  // same SYNC is what the gauge measured.
  double worst = 0.0;
  for (std::size_t k = 0; k < a_->truth.size(); ++k) {
    ASSERT_EQ(a_->truth[k].t_s, a_->run.samples[k].t_s);
    worst = std::max(worst, std::abs(a_->run.samples[k].base_x_m - a_->truth[k].base_x_m));
  }
  std::printf("canopen: max |estimated - true base deflection| = %.3e m\n", worst);
  RecordProperty("max_estimate_error_m", std::to_string(worst));
  EXPECT_LT(worst, 2e-9);
}

TEST_F(CanopenRun, BaseDeflectionWithinAFewMicrometresOfTheIdealRun) {
  SimConfig c = fig7_short();
  c.transport.kind = TransportKind::kIdeal;
  const RunResult ideal = run_scenario(c);
  ASSERT_TRUE(ideal.ok()) << ideal.error;
  const std::size_t n = std::min(ideal.samples.size(), a_->run.samples.size());
  ASSERT_GT(n, 3000U);
  double worst_est = 0.0;
  double worst_true = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_NEAR(ideal.samples[k].t_s, a_->run.samples[k].t_s, 1e-12);  // k * 1e-3 vs k * 1e6 ns * 1e-9
    worst_est = std::max(worst_est, std::abs(a_->run.samples[k].base_x_m - ideal.samples[k].base_x_m));
    worst_true = std::max(worst_true, std::abs(a_->truth[k].base_x_m - ideal.samples[k].base_x_m));
  }
  std::printf(
      "canopen vs ideal: max |d base deflection| = %.3e m (estimate), %.3e m (plant truth); "
      "peak %.3e vs %.3e m\n",
      worst_est, worst_true, a_->run.summary.peak_base_deflection_m, ideal.summary.peak_base_deflection_m);
  RecordProperty("max_diff_vs_ideal_m", std::to_string(worst_est));
  EXPECT_LT(worst_est, 2e-6);  // measured 6.5e-7 m (fig7, hold 0.3 s)
  EXPECT_LT(worst_true, 2e-6);
}

TEST(CanopenTransport, ParsedAndRefusedByTheModelLoop) {
  EXPECT_EQ(parse_transport("canopen"), TransportKind::kCanopen);
  EXPECT_EQ(transport_name(TransportKind::kCanopen), "canopen");
  SimConfig c = make_config(Profile::kRobust);
  apply_set(c, "sim.transport=canopen");
  EXPECT_EQ(c.transport.kind, TransportKind::kCanopen);
  const RunResult r = run_scenario(c);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error.find("canopen"), std::string::npos);
}

TEST(CanopenTransport, ATruthLogWriteErrorFailsTheRun) {
  if (!mujoco_available()) GTEST_SKIP() << "MuJoCo plant not built in";
  SimConfig c = fig7_short();
  c.scenario.duration_s = 0.3;
  c.scenario.path_length_m = 0.002;
  c.hold_s = 0.0;
  CanopenOptions opt;
  opt.truth_csv = "/dev/full";  // every write fails with ENOSPC, as on a full disk
  const CanopenResult r = run_canopen(c, opt);
  EXPECT_FALSE(r.run.ok());
  EXPECT_NE(r.run.error.find("cannot write truth log '/dev/full'"), std::string::npos) << r.run.error;
  EXPECT_NE(r.run.error.find("No space left on device"), std::string::npos) << r.run.error;
}

}  // namespace
}  // namespace flexarm::sim
