// Lock-step rules of fw::Cycle (CycleConfig::lockstep) and the monitors that catch lost,
// foreign and duplicate frames (docs/hil.md "Faults and detection times", "Lock-step"):
// each fault is detected in the cycle that shows it, names its cause and node, and the
// safe phase ends within kSafeMaxCycles.
#include <gtest/gtest.h>

#include "flexarm/fw/lockstep_runner.hpp"
#include "rig.hpp"

using namespace flexarm;
using namespace flexarm::test;

namespace {

hal::CanFrame frame(std::uint32_t id, std::uint8_t len) {
  hal::CanFrame f{};
  f.id = id;
  f.len = len;
  return f;
}

fw::CycleConfig<double> lockstep() {
  fw::CycleConfig<double> c{};
  c.lockstep = true;
  return c;
}

/// Brings the rig up and runs 10 clean cycles.
void up(Rig& r) {
  ASSERT_TRUE(r.bring_up());
  for (int i = 0; i < 10; ++i) r.step();
  ASSERT_FALSE(r.cycle.faulted()) << fw::fault_cause_message(r.cycle.fault().cause);
}

/// Steps until the fault (at most n cycles); returns the cycles it took (0: the next one).
int until_fault(Rig& r, int n = 20) {
  for (int k = 0; k < n; ++k) {
    r.step();
    if (r.cycle.faulted()) return k;
  }
  return -1;
}

}  // namespace

TEST(Lockstep, MissingDrivePdoIsAFaultInTheSameCycle) {
  Rig r(lockstep());
  up(r);
  r.bus.nodes[2].send_tpdo = false;
  EXPECT_EQ(until_fault(r), 0);
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kPdoMissing);
  EXPECT_EQ(r.cycle.fault().node, 3);
}

TEST(Lockstep, RealTimeWaitsForTheDeadlineInstead) {
  Rig r;  // not lock-step: one missing PDO is within the 3 ms deadline
  up(r);
  r.bus.nodes[2].send_tpdo = false;
  EXPECT_EQ(until_fault(r), 2);
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kPdoMissing);
}

TEST(Lockstep, MissingGaugeSampleNamesNode4) {
  Rig r(lockstep());
  up(r);
  r.bus.nodes[3].send_tpdo = false;
  EXPECT_EQ(until_fault(r), 0);
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kGaugeStale);
  EXPECT_EQ(r.cycle.fault().node, 4);
}

TEST(Lockstep, NoFrameFromAnyNodeIsPlantNotAnswering) {
  Rig r(lockstep());
  up(r);
  for (auto& n : r.bus.nodes) n.silent = true;
  // Other traffic on the bus does not count as an answer.
  r.bus.send(frame(0x7E0, 1));
  EXPECT_EQ(until_fault(r), 0);
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kPlantNotAnswering);
  EXPECT_EQ(r.cycle.report().node_frames, 0u);
}

TEST(Lockstep, SecondTpdo1OfANodeInOneCycleIsADuplicateNode) {
  Rig r(lockstep());
  up(r);
  // A second producer of node 2's TPDO1 (e.g. a second plant on the bus) answers this SYNC.
  r.clock.set_ns(r.t);
  r.cycle.begin(r.t);
  r.bus.process();
  r.bus.send(pdo::encode(2, pdo::Feedback{}));
  r.cycle.poll();
  r.clock.set_ns(r.t + r.compute_ns);
  r.cycle.finish();
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kDuplicateNode);
  EXPECT_EQ(r.cycle.fault().node, 2);
}

TEST(Lockstep, ForeignSyncIsAFaultInBothModes) {
  for (const bool ls : {true, false}) {
    fw::CycleConfig<double> c{};
    c.lockstep = ls;
    Rig r(c);
    up(r);
    r.bus.send(co::encode_sync({7}));
    EXPECT_EQ(until_fault(r), 0) << ls;
    EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kForeignMaster) << ls;
  }
}

TEST(Lockstep, ForeignNmtIsAFault) {
  Rig r(lockstep());
  up(r);
  r.bus.send(co::encode_nmt({co::NmtCommand::kResetNode, 2}));
  EXPECT_EQ(until_fault(r), 0);
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kForeignMaster);
  EXPECT_EQ(r.cycle.fault().node, 2);  // the node it addressed
}

TEST(Lockstep, BootUpAfterStartIsAFaultInTheCycleThatReceivesIt) {
  Rig r(lockstep());
  up(r);
  r.bus.send(co::encode_heartbeat({1, co::NmtState::kBootUp}));  // node 1 was reset
  EXPECT_EQ(until_fault(r), 0);
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kNodeNotOperational);
  EXPECT_EQ(r.cycle.fault().node, 1);
}

TEST(Lockstep, StoppedHeartbeatIsAFault) {
  Rig r(lockstep());
  up(r);
  r.bus.heartbeat_all();  // operational heartbeats seen after the start
  r.step();
  ASSERT_FALSE(r.cycle.faulted());
  r.bus.send(co::encode_heartbeat({2, co::NmtState::kStopped}));
  EXPECT_EQ(until_fault(r), 0);
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kNodeNotOperational);
  EXPECT_EQ(r.cycle.fault().node, 2);
}

TEST(Lockstep, ReceiveOverflowIsFramesLost) {
  Rig r(lockstep());
  up(r);
  // Fill the port's receive ring until it refuses a frame (the socket's SO_RXQ_OVFL).
  while (r.port.inject(frame(0x7E0, 0))) {
  }
  EXPECT_EQ(until_fault(r), 0);
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kFramesLost);
}

TEST(Lockstep, InterfaceDownAndUpBetweenCyclesIsStillAFault) {
  Rig r(lockstep());
  up(r);
  r.port.set_bus_state(hal::CanBusState::kInterfaceDown);
  r.port.set_bus_state(hal::CanBusState::kErrorActive);  // up again before the next cycle
  EXPECT_EQ(until_fault(r), 0);
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kInterfaceDown);
}

TEST(Lockstep, AFaultEndsTheWait) {
  Rig r(lockstep());
  up(r);
  r.clock.set_ns(r.t);
  r.cycle.begin(r.t);
  // The plant has not answered yet, but an EMCY came: poll() says stop waiting.
  r.bus.send(co::encode_emcy({3, 0x2310, 0x03, {}}));
  EXPECT_TRUE(r.cycle.poll());
  EXPECT_FALSE(r.cycle.report().all_arrived);
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kEmcy);
  r.cycle.finish();
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kEmcy);  // not overwritten by "incomplete"
}

TEST(Lockstep, SafePhaseEndsWhenDrivesConfirm) {
  Rig r(lockstep());
  up(r);
  r.bus.send(co::encode_emcy({1, 0x2310, 0x03, {}}));
  std::uint64_t cycles = 0;
  while (!r.cycle.safe_complete() && cycles < 2 * fw::kSafeMaxCycles) {
    r.step();
    ++cycles;
  }
  ASSERT_TRUE(r.cycle.safe_complete());
  EXPECT_EQ(r.cycle.safe_cycles(), fw::kSafeMinCycles);  // the fake drives confirm at once
  EXPECT_TRUE(r.cycle.drives_safe());
}

TEST(Lockstep, SafePhaseEndsEarlyWhenTheNodesAreSilent) {
  Rig r(lockstep());
  up(r);
  for (auto& n : r.bus.nodes) n.silent = true;
  std::uint64_t cycles = 0;
  while (!r.cycle.safe_complete() && cycles < 2 * fw::kSafeMaxCycles) {
    r.step();
    ++cycles;
  }
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kPlantNotAnswering);
  EXPECT_EQ(r.cycle.safe_cycles(), fw::kSafeMinCycles);
}

TEST(Lockstep, SafePhaseIsBoundedWhenDrivesNeverConfirm) {
  Rig r(lockstep());
  up(r);
  // Drive 2 ignores the quick stop (stays operation enabled) but keeps answering.
  r.cycle.external_fault(fw::FaultCause::kStopRequested);
  for (std::uint64_t k = 0; k < 2 * fw::kSafeMaxCycles && !r.cycle.safe_complete(); ++k) {
    r.bus.nodes[1].sm = {};
    r.bus.nodes[1].sm.on_init_complete();
    r.bus.nodes[1].sm.on_controlword(0x06);
    r.bus.nodes[1].sm.on_controlword(0x07);
    r.bus.nodes[1].sm.on_controlword(0x0F);
    r.bus.status(r.bus.nodes[1]);
    r.step();
  }
  EXPECT_TRUE(r.cycle.safe_complete());
  EXPECT_FALSE(r.cycle.drives_safe());
  EXPECT_EQ(r.cycle.safe_cycles(), fw::kSafeMaxCycles);
}

TEST(Lockstep, QuickStopGoesOutInEverySafeBatch) {
  // Even when an earlier batch was refused (interface down for a moment), every command
  // batch of the safe phase carries quick stop (RPDO2 0x0002) to all three drives.
  Rig r(lockstep());
  up(r);
  r.port.set_bus_state(hal::CanBusState::kInterfaceDown);
  r.step();  // the fault cycle: its batch is refused
  ASSERT_EQ(r.cycle.fault().cause, fw::FaultCause::kInterfaceDown);
  r.port.set_bus_state(hal::CanBusState::kErrorActive);
  const std::size_t first = r.rec.batches.size();
  for (int k = 0; k < 5; ++k) r.step();
  int command_batches = 0;
  for (std::size_t b = first; b < r.rec.batches.size(); ++b) {
    int rpdo1 = 0;
    int quick_stop = 0;
    for (const auto& f : r.rec.batches[b]) {
      const auto kind = co::classify(f.id).kind;
      if (kind == co::CobKind::kRpdo1) ++rpdo1;
      if (kind == co::CobKind::kRpdo2 && f.len == 2 && f.data[0] == 0x02 && f.data[1] == 0x00) ++quick_stop;
    }
    if (rpdo1 == 0) continue;  // the SYNC batch
    ++command_batches;
    EXPECT_EQ(quick_stop, 3) << "batch " << b;
  }
  EXPECT_EQ(command_batches, 5);
}

namespace {

/// Start-up with NMT reset communication (flexarm-ctl's, both modes) on the rig's bus:
/// the fake nodes answer the reset with their boot-ups (plant 1); at step `second_at` a
/// second plant powers up on the same bus and sends the boot-ups of nodes 1-4 too. It
/// booted after the master's reset (flexarm-plant drops what was queued before it existed),
/// so it answers as unconfigured nodes 1-4. Returns the start-up status.
fw::Startup::Status startup_with_second_plant(Rig& r, fw::Startup& s, int second_at) {
  for (int i = 0; i < 2000; ++i) {
    r.cycle.master().receive();
    const auto st = s.poll(r.clock.now_ns());
    r.bus.process();
    if (i == 0) r.bus.boot_all();          // plant 1: boot-up after the reset
    if (i == second_at) r.bus.boot_all();  // plant 2 powers up
    if (st != fw::Startup::Status::kBusy) return st;
    r.clock.advance_ns(kMs / 4);
  }
  return s.status();
}

bool nmt_start_sent(const Rig& r) {
  for (const auto& f : r.bus.log) {
    co::NmtMessage m{};
    if (co::classify(f.id).kind == co::CobKind::kNmt && co::decode_nmt(f, m) == co::DecodeStatus::kOk &&
        m.command == co::NmtCommand::kStart) {
      return true;
    }
  }
  return false;
}

}  // namespace

// A second flexarm-plant that appears during start-up (HIL second_plant under load: it
// booted after flexarm-ctl's reset) gets NMT start without the SDO configuration. Its
// boot-ups came before NMT start, so the cycle never saw a reset; both plants then answer
// and the cycle reported causes other than the duplicate node (in-process with two
// EmulatedBus: "drive left operation enabled" from the second plant's statusword; in a
// loaded HIL run: the control law's torque limit after 60 running cycles). The second
// boot-up names the node before NMT start, whenever it comes.
TEST(Lockstep, SecondPlantBootingDuringStartUpFailsItNamingTheNode) {
  for (const int second_at : {0, 1, 5, 20}) {  // with plant 1's boot-ups, then in the SDO configuration
    Rig r(lockstep());
    r.sp.reset_communication = true;
    fw::Startup s(r.cycle.master(), r.sp);
    ASSERT_EQ(startup_with_second_plant(r, s, second_at), fw::Startup::Status::kFailed) << second_at;
    EXPECT_EQ(s.error().error, fw::StepError::kBootUpAgain) << second_at;
    EXPECT_EQ(s.error().node, 1) << second_at;
    EXPECT_FALSE(nmt_start_sent(r)) << second_at;
    if (second_at == 20) {  // in the middle of the SDO configuration
      EXPECT_GT(s.sdo_transfers(), 0u);
      EXPECT_LT(s.sdo_transfers(), fw::Startup::kDriveItems * 3u * 2u + 2u);
    }
  }
}

TEST(Lockstep, OneBootUpPerNodeAfterTheResetStartsNormally) {
  Rig r(lockstep());
  r.sp.reset_communication = true;
  fw::Startup s(r.cycle.master(), r.sp);
  ASSERT_EQ(startup_with_second_plant(r, s, -1), fw::Startup::Status::kDone);
  EXPECT_TRUE(nmt_start_sent(r));
}

TEST(Lockstep, BootUpOnceSeenFailsStartUpWithoutReset) {
  Rig r(lockstep());  // sp.reset_communication = false: a boot-up or heartbeat is enough
  fw::Startup s(r.cycle.master(), r.sp);
  r.bus.boot_all();
  for (int i = 0; i < 2000 && s.status() == fw::Startup::Status::kBusy; ++i) {
    r.cycle.master().receive();
    s.poll(r.clock.now_ns());
    r.bus.process();
    if (i == 5) r.bus.send(co::encode_heartbeat({3, co::NmtState::kBootUp}));  // node 3 again
    r.clock.advance_ns(kMs / 4);
  }
  ASSERT_EQ(s.status(), fw::Startup::Status::kFailed);
  EXPECT_EQ(s.error().error, fw::StepError::kBootUpAgain);
  EXPECT_EQ(s.error().node, 3);
  EXPECT_FALSE(nmt_start_sent(r));
}

// ---- the runner's stop test: one integer compare against stop_threshold_ns -----------
namespace {
template <class S> fw::Quintic<S> plan_at(double t0_s, double duration_s) {
  fw::Quintic<S> p{};
  p.t0_s = fw::from_double<fw::Time_s<S>>(t0_s);
  p.duration_s = fw::from_double<fw::Time_s<S>>(duration_s);
  return p;
}
/// stop_test_ns(t) == (t >= stop_threshold_ns) at t; counts the slots where it is true.
template <class S>
void expect_threshold_matches(const fw::Quintic<S>& plan, const fw::LockstepRunConfig& rc, std::uint64_t period,
                              std::uint64_t t) {
  const std::uint64_t thr = fw::stop_threshold_ns(plan, rc, period);
  EXPECT_EQ(fw::stop_test_ns(t, plan, rc, period), t >= thr) << "t_ns " << t << " threshold " << thr;
}
template <class S> void check_stop_threshold() {
  const fw::LockstepRunConfig rc{};
  const fw::CycleConfig<S> cc{};
  const std::uint64_t period = cc.period_ns;
  // The fig7 run's first plan (the scenario's, what control_init plans) and re-plans
  // starting on grid slots, as the law makes them (t0 on the grid, any duration).
  fw::Measurement<S> m0{};
  const fw::Quintic<S> first = fw::control_init(cc.arm, cc.scenario, m0).plan;
  std::vector<fw::Quintic<S>> sweep{first, plan_at<S>(2.0, 1.5), plan_at<S>(3.2, 0.9), plan_at<S>(4.0, 0.25)};
  // Every grid slot of the run (and beyond its end), for these plans.
  for (const auto& p : sweep) {
    const std::uint64_t thr = fw::stop_threshold_ns(p, rc, period);
    ASSERT_GT(thr, 0u);
    ASSERT_LT(thr, 10'000'000'000ULL);
    for (std::uint64_t t = 0; t <= thr + 100 * period; t += period) expect_threshold_matches(p, rc, period, t);
  }
  // The edges, for many re-plans: the threshold and its neighbours, the slots around it.
  for (int k = 0; k < 6000; k += 7) {
    for (const double dur : {0.05, 0.3, 1.0 / 3.0, 1.25, 2.5}) {
      const auto p = plan_at<S>(k * 1e-3, dur);
      const std::uint64_t thr = fw::stop_threshold_ns(p, rc, period);
      ASSERT_TRUE(fw::stop_test_ns(thr, p, rc, period)) << k << " " << dur;
      ASSERT_FALSE(fw::stop_test_ns(thr - 1, p, rc, period)) << k << " " << dur;
      for (const std::uint64_t t : {thr + 1, thr - 2, (thr / period) * period, (thr / period + 1) * period}) {
        expect_threshold_matches(p, rc, period, t);
      }
    }
  }
}
}  // namespace

TEST(LockstepRunner, StopThresholdIsTheStopTestDouble) { check_stop_threshold<double>(); }
TEST(LockstepRunner, StopThresholdIsTheStopTestFloat) { check_stop_threshold<float>(); }
TEST(LockstepRunner, StopThresholdIsTheStopTestFixed) { check_stop_threshold<fw::FixedPoint>(); }

// first_true_ns: any guess gives the first true time (the bracket is only a start).
TEST(LockstepRunner, FirstTrueNsFindsTheEdgeFromAnyGuess) {
  constexpr std::uint64_t kNever = fw::kStopNeverNs<double>;
  for (const std::uint64_t edge :
       {std::uint64_t{0}, std::uint64_t{1}, std::uint64_t{4'500'499'999}, kNever - 1, kNever}) {
    const auto holds = [edge](std::uint64_t t) { return t >= edge; };
    for (const std::uint64_t guess :
         {std::uint64_t{0}, edge, edge + 3, edge > 5 ? edge - 5 : 0, kNever, ~std::uint64_t{0}}) {
      EXPECT_EQ(fw::first_true_ns(holds, guess, kNever), edge) << "guess " << guess;
    }
  }
  EXPECT_EQ(fw::first_true_ns([](std::uint64_t) { return false; }, 5, kNever), kNever);
  EXPECT_EQ(fw::kStopNeverNs<fw::FixedPoint>, std::uint64_t{1} << 37U);  // Time_s: 2^-25 s
}
