// The fixed-point controller (fw::FixedPoint) against double:
//  - every quantity's format has >= 2x headroom over the sizing runs (the four runs of
//    Sec. IV.C and the 32-run path-length sweep), re-measured with the instrumented
//    family (docs/fixed-point.md, "Range table");
//  - open loop, one step from double's state: torques within one CAN LSB (1e-5 Nm) on
//    >= 99.9 % of the steps away from the fold (|det A| > 2e-5), within 2 LSB near it;
//  - closed loop against MuJoCo (ideal transport and the in-process CANopen cycle): no
//    fault, the same number of det A sign changes, peak base deflection within 5 %;
//  - bit-identical outputs on repeated runs; a saturation is a fault.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/fixed_convert.hpp"
#include "flexarm/sim/canopen_run.hpp"
#include "flexarm/sim/config.hpp"
#include "flexarm/sim/replay.hpp"
#include "flexarm/sim/run.hpp"

namespace flexarm::sim {
namespace {

SimConfig scenario(const char* name) {
  SimConfig c{};
  apply_toml_file(c, resolve_scenario_path(name));
  c.record_timeseries = true;
  return c;
}

std::vector<double> sweep_lengths_mm() {
  std::vector<double> l;
  for (int mm = 16; mm <= 196; mm += 12) l.push_back(mm);  // tools/make-results.sh: 0.016:0.012:0.2
  return l;
}

TEST(FixedPointRanges, EveryFormatHasTwiceTheMeasuredRange) {
  const auto runs = sizing_runs(sweep_lengths_mm(), {3.5, 9.0});
  ASSERT_EQ(runs.size(), 36U);
  const auto rows = measure_ranges(runs);
  ASSERT_GT(rows.size(), 40U);
  for (const RangeRow& r : rows) {
    EXPECT_GT(r.count, 0U) << r.name;
    if (r.exempt()) continue;
    EXPECT_GE(r.headroom(), 2.0) << r.name << ": max |value| " << r.max_abs << " in Q" << 31 + r.fixed_exp << "."
                                 << -r.fixed_exp;
  }
}

TEST(FixedPointAccuracy, OpenLoopTorquesWithinOneCanLsb) {
  std::vector<std::string> names;
  const auto runs = sizing_runs({}, {}, &names);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const ReplayAccuracy a = replay_accuracy_fixed(runs[i].first, runs[i].second, true, names[i]);
    std::printf("%s: %ld steps, %.3f %% within 1 LSB away from the fold, max %.3g Nm away, %.3g Nm near\n",
                names[i].c_str(), a.steps, 100.0 * a.far_fraction(), a.max_far_Nm, a.max_near_Nm);
    EXPECT_FALSE(a.fault.has_value()) << names[i] << ": " << a.fault.value_or("");
    EXPECT_GT(a.far_steps, 10000) << names[i];
    EXPECT_GE(a.far_fraction(), 0.999) << names[i];
    EXPECT_LE(a.max_near_Nm, 2e-5) << names[i];
    EXPECT_EQ(a.mode_mismatches, 0) << names[i];
  }
}

void expect_close_to_double(const RunResult& fx, const RunResult& db, const std::string& what) {
  ASSERT_TRUE(fx.ok()) << fx.error;
  ASSERT_TRUE(db.ok()) << db.error;
  EXPECT_FALSE(fx.summary.fault.has_value()) << what << ": " << fx.summary.fault.value_or("");
  EXPECT_EQ(fx.summary.det_a_sign_changes, db.summary.det_a_sign_changes) << what;
  const double ratio = fx.summary.peak_base_deflection_m / db.summary.peak_base_deflection_m;
  std::printf("%s: peak base deflection fixed %.6e m, double %.6e m (ratio %.5f); max |tip y error| %.3e / %.3e m\n",
              what.c_str(), fx.summary.peak_base_deflection_m, db.summary.peak_base_deflection_m, ratio,
              fx.summary.max_tip_y_error_m, db.summary.max_tip_y_error_m);
  EXPECT_NEAR(ratio, 1.0, 0.05) << what;
}

TEST(FixedPointClosedLoop, FourRunsMatchDouble) {
  for (const char* f : {"fig3", "fig4", "fig6", "fig7", "fig7-com"}) {
    SimConfig c = scenario(f);
    const RunResult db = run_scenario(c);
    c.scalar = ScalarKind::kFixed;
    const RunResult fx = run_scenario(c);
    expect_close_to_double(fx, db, f);
    EXPECT_EQ(fx.summary.cycles, db.summary.cycles) << f;
  }
}

TEST(FixedPointClosedLoop, CanopenCycleMatchesDouble) {
  SimConfig c = scenario("fig7-com");
  c.hold_s = 1.0;
  c.transport.kind = TransportKind::kCanopen;
  const CanopenResult db = run_canopen(c);
  c.scalar = ScalarKind::kFixed;
  const CanopenResult fx = run_canopen(c);
  expect_close_to_double(fx.run, db.run, "fig7-com canopen");
}

TEST(FixedPointClosedLoop, RepeatedRunsAreBitIdentical) {
  SimConfig c = scenario("fig7-com");
  c.hold_s = 0.5;
  c.scalar = ScalarKind::kFixed;
  const RunResult a = run_scenario(c);
  const RunResult b = run_scenario(c);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  ASSERT_FALSE(a.samples.empty());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    for (std::size_t j = 0; j < 3; ++j) ASSERT_EQ(a.samples[i].tau_Nm[j], b.samples[i].tau_Nm[j]) << i;
    ASSERT_EQ(a.samples[i].base_x_m, b.samples[i].base_x_m) << i;
  }
}

TEST(FixedPointLaw, SaturationIsAFault) {
  using X = fw::FixedPoint;
  const fw::ArmParams<X> arm{};
  fw::ControlParams<X> cp{};
  cp.kp_x_1_s2 = fw::Gain_1_s2<X>::max();  // 5.2e5 1/s^2: a 0.1 mm error needs 52 m/s^2
  const fw::ScenarioParams<X> sc{};
  fw::Measurement<X> m{};
  m.q_rad = fw::Vec3<fw::Angle_rad<X>>(fw::Angle_rad<X>(0.0), fw::Angle_rad<X>(0.349065850398865915),
                                       fw::Angle_rad<X>(0.349065850398865915));
  fw::ControllerState<X> st = fw::control_init(arm, sc, m);
  st.path.start_m.x() = fw::Position_m<X>(fw::Position_m<X>(st.path.start_m.x()) + fw::Position_m<X>(1e-4));
  const fw::ControlOutput<X> out = fw::control_step(arm, cp, st, m, fw::Time_s<X>(0.0));
  EXPECT_EQ(out.mode, fw::Mode::kFault);
  EXPECT_EQ(out.fault, fw::Fault::kArithmeticOverflow);
  EXPECT_EQ(out.tau_Nm[0].raw(), 0);
  // The same step with the shipped gain runs.
  fw::ControllerState<X> st2 = fw::control_init(arm, sc, m);
  const fw::ControlOutput<X> ok = fw::control_step(arm, fw::ControlParams<X>{}, st2, m, fw::Time_s<X>(0.0));
  EXPECT_NE(ok.mode, fw::Mode::kFault) << fw::fault_message(ok.fault);
}

}  // namespace
}  // namespace flexarm::sim
