// Cycle ordering (SYNC first, torques after the feedback, all three in one batch),
// overrun counting and the period grid, on an injected clock.
#include <gtest/gtest.h>

#include "rig.hpp"

using namespace flexarm;
using namespace flexarm::test;

namespace {
bool is_rpdo1(const hal::CanFrame& f) { return co::classify(f.id).kind == co::CobKind::kRpdo1; }
}  // namespace

TEST(Cycle, SyncFirstTorquesAfterFeedbackInOneBatch) {
  Rig r;
  ASSERT_TRUE(r.bring_up());
  for (int i = 0; i < 5; ++i) r.step();
  r.rec.batches.clear();
  const std::size_t rx_before = r.port.counters().rx_frames;
  const auto& rep = r.step();
  EXPECT_TRUE(rep.all_arrived);
  EXPECT_TRUE(rep.law_ran);
  EXPECT_EQ(rep.phase, fw::CyclePhase::kRunning);
  ASSERT_GE(r.rec.batches.size(), 2u);
  // Batch 1: the SYNC (first frame of the cycle), nothing else but a due heartbeat.
  ASSERT_FALSE(r.rec.batches[0].empty());
  EXPECT_EQ(r.rec.batches[0][0].id, 0x080u);
  for (const auto& f : r.rec.batches[0]) EXPECT_FALSE(is_rpdo1(f));
  // Batch 2: the three torque RPDOs together, after the four feedback frames came in.
  const auto& b = r.rec.batches[1];
  std::vector<std::uint32_t> ids;
  for (const auto& f : b) {
    if (is_rpdo1(f)) ids.push_back(f.id);
  }
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{0x201, 0x202, 0x203}));
  EXPECT_EQ(r.rec.batches.size(), 2u);
  EXPECT_GE(r.port.counters().rx_frames - rx_before, 4u);
  // The commands were sent compute_ns after the SYNC (latency measured on the clock).
  EXPECT_EQ(rep.finish_ns - rep.t_start_ns, r.compute_ns);
}

TEST(Cycle, TorqueAppliedOnePeriodLater) {
  Rig r;
  ASSERT_TRUE(r.bring_up());
  for (int i = 0; i < 20; ++i) r.step();
  const auto& rep = r.step();
  const auto sent = rep.out.tau_Nm;
  r.step();  // the drives latch at this SYNC what the previous cycle sent
  const auto applied = r.bus.applied_torque_Nm();
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(applied[static_cast<std::size_t>(i)], sent[i], 0.5e-5);
}

TEST(Cycle, OverrunCountedNextCycleOnTheGrid) {
  Rig r;
  ASSERT_TRUE(r.bring_up());
  r.step();
  const std::uint64_t t0 = r.t;
  const std::uint64_t overruns0 = r.cycle.overruns();
  r.compute_ns = 1500 * kUs;  // work ends 1.5 ms after SYNC
  const auto& rep = r.step();
  EXPECT_TRUE(rep.overrun);
  EXPECT_EQ(r.cycle.overruns(), overruns0 + 1);
  EXPECT_EQ(r.cycle.skipped_slots(), 1u);
  EXPECT_EQ(r.cycle.next_start_ns(), t0 + 2 * kMs);  // slot t0+1ms skipped, grid kept
  r.compute_ns = 3200 * kUs;
  r.step();
  EXPECT_EQ(r.cycle.overruns(), overruns0 + 2);
  EXPECT_EQ(r.cycle.skipped_slots(), 4u);
  EXPECT_EQ(r.cycle.next_start_ns(), t0 + 6 * kMs);
  r.compute_ns = 999 * kUs;
  r.step();
  EXPECT_EQ(r.cycle.overruns(), overruns0 + 2);
  EXPECT_EQ(r.cycle.next_start_ns(), t0 + 7 * kMs);
  // The SYNC producer stayed on the same grid (counter skipped the missed slots).
  EXPECT_EQ(r.cycle.master().sync_window().last_sync_ns, t0 + 6 * kMs);
}

TEST(Cycle, RunOnceWaitsUntilAllArrivedOrDeadline) {
  Rig r;
  ASSERT_TRUE(r.bring_up());
  r.clock.set_ns(r.t);
  int waits = 0;
  const auto& rep = r.cycle.run_once(r.t, [&](std::uint64_t deadline) {
    ++waits;
    EXPECT_EQ(deadline, r.t + r.cfg.collect_window_ns);
    r.bus.process();  // the "plant" answers the SYNC
    r.clock.advance_ns(100 * kUs);
    return true;
  });
  EXPECT_EQ(waits, 1);
  EXPECT_TRUE(rep.all_arrived);
  // A silent gauge: waits until the collect deadline, the cycle is incomplete.
  r.t = r.cycle.next_start_ns();
  r.bus.process();
  r.bus.nodes[3].send_tpdo = false;
  r.clock.set_ns(r.t);
  waits = 0;
  const auto& rep2 = r.cycle.run_once(r.t, [&](std::uint64_t) {
    ++waits;
    r.bus.process();
    r.clock.advance_ns(100 * kUs);
    return true;
  });
  EXPECT_EQ(waits, 7);  // 700 us window in 100 us waits
  EXPECT_FALSE(rep2.all_arrived);
  EXPECT_EQ(rep2.arrived_mask, 0x07);
  EXPECT_EQ(r.cycle.phase(), fw::CyclePhase::kRunning);  // one missing sample is tolerated
}

TEST(Cycle, StopDisablesDrives) {
  Rig r;
  ASSERT_TRUE(r.bring_up());
  for (int i = 0; i < 5; ++i) r.step();
  r.cycle.request_stop();
  for (int i = 0; i < 50 && r.cycle.phase() != fw::CyclePhase::kStopped; ++i) r.step();
  EXPECT_EQ(r.cycle.phase(), fw::CyclePhase::kStopped);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(r.bus.nodes[i].sm.state, cia402::State::kSwitchOnDisabled);
  EXPECT_FALSE(r.cycle.faulted());
}

// One source for the period (issue 12): CycleConfig::period_ns sets the slot grid, the
// SYNC producer and the estimator's sample period. At 2 ms every one of them follows.
TEST(Cycle, PeriodOfTheConfigSetsSyncGridAndEstimator) {
  fw::CycleConfig<double> cfg{};
  cfg.period_ns = 2 * kMs;
  Rig r(cfg);
  ASSERT_TRUE(r.bring_up());
  EXPECT_EQ(r.cycle.master().sync_producer().period_ns, 2 * kMs);
  for (int i = 0; i < 20; ++i) {
    const std::uint64_t t0 = r.t;
    r.rec.batches.clear();
    const auto& rep = r.step();
    EXPECT_TRUE(rep.sync_sent);
    ASSERT_FALSE(r.rec.batches.empty());
    EXPECT_EQ(r.rec.batches[0][0].id, 0x080u);  // a SYNC opens every 2 ms slot
    EXPECT_EQ(r.t - t0, 2 * kMs);
  }
  // The base estimator was designed for 2 ms, not for EstimatorParams' default 1 ms.
  fw::EstimatorParams<double> p2{};
  p2.period_s = 2e-3;
  fw::BaseEstimator<double> e2;
  fw::BaseEstimator<double> e1;
  ASSERT_TRUE(e2.init(cfg.arm, p2));
  ASSERT_TRUE(e1.init(cfg.arm, fw::EstimatorParams<double>{}));
  EXPECT_TRUE(r.cycle.estimator().same_constants(e2));
  EXPECT_FALSE(r.cycle.estimator().same_constants(e1));
  // The joint observers too.
  EXPECT_TRUE(r.cycle.joint_observer().same_constants(fw::make_estimators(cfg.arm, p2).joints));
  EXPECT_FALSE(
      r.cycle.joint_observer().same_constants(fw::make_estimators(cfg.arm, fw::EstimatorParams<double>{}).joints));
  // ... and the default config is the protocol's 0x1006.
  EXPECT_EQ(fw::CycleConfig<double>{}.period_ns, std::uint64_t{hal::canopen::kCyclePeriod_us} * kUs);
}

namespace {
/// The law's part of a report is as a value-initialised report has it.
template <class S> void expect_law_part_zero(const fw::CycleReport<S>& r) {
  const fw::CycleReport<S> zero{};
  EXPECT_EQ(r.t_s, zero.t_s);
  EXPECT_EQ(r.meas.q_rad, zero.meas.q_rad);
  EXPECT_EQ(r.meas.qd_rad_s, zero.meas.qd_rad_s);
  EXPECT_EQ(r.meas.base_deflection_m, zero.meas.base_deflection_m);
  EXPECT_EQ(r.q_meas_rad, zero.q_meas_rad);
  EXPECT_EQ(r.qd_meas_rad_s, zero.qd_meas_rad_s);
  EXPECT_EQ(r.gauge_m, zero.gauge_m);
  EXPECT_EQ(r.out.tau_Nm, zero.out.tau_Nm);
  EXPECT_EQ(r.out.mode, zero.out.mode);
}
}  // namespace

// start_report + clear_law_part give a value-initialised report (the cycle's per-cycle
// reset without zeroing the law's part when the law overwrites it anyway).
TEST(Cycle, StartReportAndClearLawPartGiveAFreshReport) {
  fw::CycleReport<double> r{};
  r.cycle = 7;
  r.phase = fw::CyclePhase::kRunning;
  r.t_start_ns = 5;
  r.finish_ns = 9;
  r.arrived_mask = 0xF;
  r.all_arrived = r.sync_sent = r.law_ran = r.overrun = true;
  r.node_frames = 4;
  r.commands_sent = 3;
  r.t_s = 1.5;
  r.meas.q_rad.setConstant(0.25);
  r.meas.qd_rad_s.setConstant(-0.5);
  r.meas.base_deflection_m = 0.002;
  r.q_meas_rad.setConstant(0.125);
  r.qd_meas_rad_s.setConstant(2.0);
  r.gauge_m = 0.001;
  r.out.tau_Nm.setConstant(3.0);
  r.out.mode = fw::Mode::kFault;
  fw::start_report(r, 42, 1'000'000);
  EXPECT_EQ(r.cycle, 42u);
  EXPECT_EQ(r.t_start_ns, 1'000'000u);
  EXPECT_EQ(r.phase, fw::CyclePhase::kIdle);
  EXPECT_EQ(r.finish_ns, 0u);
  EXPECT_EQ(r.arrived_mask, 0u);
  EXPECT_FALSE(r.all_arrived || r.sync_sent || r.law_ran || r.overrun);
  EXPECT_EQ(r.node_frames, 0u);
  EXPECT_EQ(r.commands_sent, 0u);
  EXPECT_EQ(r.out.mode, fw::Mode::kFault);  // the law's part is left alone
  fw::clear_law_part(r);
  expect_law_part_zero(r);
}

// A cycle that does not run the law, after cycles that did, reports a zero law part (as
// when every cycle's report was value-initialised).
TEST(Cycle, ReportAfterTheLawStoppedHasZeroLawPart) {
  Rig r;
  ASSERT_TRUE(r.bring_up());
  for (int i = 0; i < 5; ++i) r.step();
  const auto& running = r.step();
  ASSERT_TRUE(running.law_ran);
  EXPECT_NE(running.q_meas_rad, fw::CycleReport<double>{}.q_meas_rad);
  r.cycle.request_stop();
  const auto& stopping = r.step();
  EXPECT_FALSE(stopping.law_ran);
  EXPECT_EQ(stopping.phase, fw::CyclePhase::kStopping);
  expect_law_part_zero(stopping);
}
