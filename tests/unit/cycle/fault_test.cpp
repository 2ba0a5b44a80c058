// Every fault's detection time on the injected clock, and the safe state: zero torque and
// quick stop (controlword 0x02) on all drives, the fault naming node and cause.
#include <gtest/gtest.h>

#include <functional>
#include <limits>

#include "rig.hpp"

using namespace flexarm;
using namespace flexarm::test;

namespace {

struct Detected {
  fw::CycleFault fault;
  int cycles = -1;             ///< cycles from the injection to the detection
  std::uint64_t after_ns = 0;  ///< detection time - reference time
};

/// Brings the rig up, runs 10 cycles, calls inject() before cycle 0 (reference time =
/// that cycle's slot unless ref_ns is set by inject), runs until the fault.
Detected run_fault(Rig& r, const std::function<void(std::uint64_t& ref_ns)>& inject, int max_cycles = 400) {
  EXPECT_TRUE(r.bring_up());
  for (int i = 0; i < 10; ++i) r.step();
  EXPECT_FALSE(r.cycle.faulted());
  Detected d{};
  std::uint64_t ref = r.t;
  inject(ref);
  for (int k = 0; k < max_cycles; ++k) {
    r.step();
    if (r.cycle.faulted()) {
      d.fault = r.cycle.fault();
      d.cycles = k;
      d.after_ns = d.fault.t_ns - ref;
      break;
    }
  }
  EXPECT_EQ(r.cycle.phase(), fw::CyclePhase::kSafe);
  // Safe state on the bus: the last command batch holds zero torques, and the drives got
  // quick stop (0x02) as their controlword.
  r.step();
  const auto& last = r.rec.batches.back();
  int zero = 0;
  for (const auto& f : last) {
    if (co::classify(f.id).kind == co::CobKind::kRpdo1) {
      EXPECT_EQ(f.data[0] | f.data[1], 0);
      ++zero;
    }
  }
  EXPECT_EQ(zero, 3);
  for (std::size_t i = 0; i < 3; ++i) {
    const auto s = r.bus.nodes[i].sm.state;
    if (!r.bus.nodes[i].silent && r.port.bus_state() == hal::CanBusState::kErrorActive) {
      EXPECT_TRUE(s == cia402::State::kSwitchOnDisabled || s == cia402::State::kQuickStopActive ||
                  s == cia402::State::kFault)
          << "drive " << i + 1 << " " << cia402::name(s);
    }
  }
  return d;
}

}  // namespace

TEST(Fault, HeartbeatLost) {
  fw::CycleConfig<double> c{};
  c.control.torque_limit_Nm = 1e3;  // the fake plant does not move: let the law saturate
  Rig r(c);
  std::uint64_t last_hb = 0;
  const auto d = run_fault(r, [&](std::uint64_t& ref) {
    r.bus.nodes[1].send_heartbeat = false;
    last_hb = r.hb_next - 100 * kMs;  // the last heartbeat node 2 sent
    ref = last_hb;
  });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kHeartbeatLost);
  EXPECT_EQ(d.fault.node, 2);
  // 250 ms consumer time: first check after last + 250 ms (cycle finish at slot + 0.2 ms).
  EXPECT_GT(d.after_ns, 250 * kMs);
  EXPECT_LE(d.after_ns, 251 * kMs);
}

TEST(Fault, EmcyFromDrive) {
  Rig r;
  const auto d = run_fault(r, [&](std::uint64_t&) { r.bus.send(co::encode_emcy({3, 0x2310, 0x03, {}})); });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kEmcy);
  EXPECT_EQ(d.fault.node, 3);
  EXPECT_EQ(d.fault.emcy_code, 0x2310);
  EXPECT_EQ(d.cycles, 0);  // the cycle that received it
}

TEST(Fault, Cia402FaultOfDrive) {
  Rig r;
  const auto d = run_fault(r, [&](std::uint64_t&) {
    r.bus.nodes[0].sm.on_fault();
    r.bus.nodes[0].sm.on_fault_reaction_done();
    r.bus.status(r.bus.nodes[0]);
  });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kDriveFault);
  EXPECT_EQ(d.fault.node, 1);
  EXPECT_EQ(d.cycles, 0);
}

TEST(Fault, DriveFeedbackPdoMissing) {
  Rig r;
  std::uint64_t last = 0;
  const auto d = run_fault(r, [&](std::uint64_t& ref) {
    r.bus.nodes[2].send_tpdo = false;
    last = r.t - kMs;  // last feedback: sampled at the previous SYNC
    ref = last;
  });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kPdoMissing);
  EXPECT_EQ(d.fault.node, 3);
  // Deadline 3 ms: detected at the first cycle finish more than 3 ms after the last PDO.
  EXPECT_EQ(d.after_ns, 3 * kMs + 200 * kUs);
  EXPECT_EQ(d.cycles, 2);
}

TEST(Fault, GaugeDataStale) {
  Rig r;
  const auto d = run_fault(r, [&](std::uint64_t& ref) {
    r.bus.nodes[3].send_tpdo = false;
    ref = r.t - kMs;
  });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kGaugeStale);
  EXPECT_EQ(d.fault.node, 4);
  EXPECT_EQ(d.after_ns, 3 * kMs + 200 * kUs);
}

TEST(Fault, JointSpeedLimitFromControlLaw) {
  Rig r;
  // 3.1 rad/s: above the 3 rad/s limit, still inside the 0x2010 range (+-3.1415 rad/s).
  const auto d = run_fault(r, [&](std::uint64_t&) { r.bus.qd[1] = 3.1; });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kControlLaw);
  EXPECT_EQ(d.fault.law, fw::Fault::kJointSpeedLimit);
  EXPECT_EQ(d.cycles, 0);
}

TEST(Fault, TorqueLimitFromControlLaw) {
  fw::CycleConfig<double> c{};
  c.control.torque_limit_Nm = 1e-9;
  Rig r(c);
  EXPECT_TRUE(r.bring_up());
  // At rest at t = 0 the torque is ~0; the next cycle's exceeds 1e-9 Nm.
  for (int i = 0; i < 3 && !r.cycle.faulted(); ++i) r.step();
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kControlLaw);
  EXPECT_EQ(r.cycle.fault().law, fw::Fault::kTorqueLimit);
  EXPECT_LE(r.cycle.run_cycles(), 2u);
  EXPECT_EQ(r.bus.nodes[0].torque_pending, 0);  // the batch after the fault: zero torque
}

TEST(Fault, BusOff) {
  Rig r;
  const auto d = run_fault(r, [&](std::uint64_t&) { r.port.set_bus_state(hal::CanBusState::kBusOff); });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kBusOff);
  EXPECT_EQ(d.cycles, 0);
}

TEST(Fault, InterfaceDown) {
  Rig r;
  const auto d = run_fault(r, [&](std::uint64_t&) { r.port.set_bus_state(hal::CanBusState::kInterfaceDown); });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kInterfaceDown);
  EXPECT_EQ(d.cycles, 0);
}

TEST(Fault, NodeLeftOperational) {
  Rig r;
  const auto d = run_fault(r, [&](std::uint64_t&) {
    r.bus.nodes[3].nmt = co::NmtState::kPreOperational;
    r.bus.heartbeat_all();
  });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kNodeNotOperational);
  EXPECT_EQ(d.fault.node, 4);
  EXPECT_EQ(d.cycles, 0);
}

TEST(Fault, EnableTimeoutNamesDrive) {
  fw::CycleConfig<double> c{};
  c.enable_timeout_ns = 100 * kMs;
  Rig r(c);
  r.bus.nodes[1].send_tpdo = false;  // drive 2 never gives feedback
  EXPECT_FALSE(r.bring_up());
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kEnableTimeout);
  EXPECT_EQ(r.cycle.fault().node, 2);
}

TEST(Fault, ExternalStopRequest) {
  Rig r;
  ASSERT_TRUE(r.bring_up());
  r.cycle.external_fault(fw::FaultCause::kPlantNotAnswering);
  r.step();
  EXPECT_EQ(r.cycle.phase(), fw::CyclePhase::kSafe);
  EXPECT_STREQ(fw::fault_cause_message(r.cycle.fault().cause), "plant not answering");
}

TEST(Fault, DriveLeftOperationEnabled) {
  Rig r;
  const auto d = run_fault(r, [&](std::uint64_t&) {
    r.bus.nodes[1].sm.on_controlword(0x02);  // e.g. a local quick stop at the drive
    r.bus.status(r.bus.nodes[1]);
  });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kDriveNotEnabled);
  EXPECT_EQ(d.fault.node, 2);
  EXPECT_EQ(d.cycles, 0);
}

TEST(Fault, BusErrorPassive) {
  Rig r;
  const auto d = run_fault(r, [&](std::uint64_t&) { r.port.set_bus_state(hal::CanBusState::kErrorPassive); });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kBusErrorPassive);
  EXPECT_EQ(d.cycles, 0);
}

TEST(Fault, GaugeSensorFaultValueIsAFaultNotAZeroDeflection) {
  // A NaN deflection is sent as the gauge's sensor-fault value (INT32 min, 0x2100), not as
  // 0 m: the cycle that receives it goes to the safe state.
  Rig r;
  const auto d = run_fault(r, [&](std::uint64_t&) { r.bus.deflection_m = std::numeric_limits<double>::quiet_NaN(); });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kGaugeSensorFault);
  EXPECT_EQ(d.fault.node, 4);
  EXPECT_EQ(d.cycles, 0);
  EXPECT_FALSE(r.cycle.master().gauge().evaluate(r.t).usable);
  EXPECT_GE(r.cycle.master().gauge().sensor_faults(), 1u);
}

TEST(Fault, GaugeSensorFaultInfiniteDeflection) {
  Rig r;
  const auto d = run_fault(r, [&](std::uint64_t&) { r.bus.deflection_m = std::numeric_limits<double>::infinity(); });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kGaugeSensorFault);
  EXPECT_EQ(d.fault.node, 4);
}

TEST(Fault, EmcyFromGauge) {
  // Gauge EMCYs were decoded and dropped; 0x7300 (sensor) is the gauge's sensor fault.
  Rig r;
  const auto d = run_fault(r, [&](std::uint64_t&) { r.bus.send(co::encode_emcy({4, 0x7300, 0x01, {}})); });
  EXPECT_EQ(d.fault.cause, fw::FaultCause::kGaugeSensorFault);
  EXPECT_EQ(d.fault.node, 4);
  EXPECT_EQ(d.fault.emcy_code, 0x7300);
  EXPECT_EQ(d.cycles, 0);
}
