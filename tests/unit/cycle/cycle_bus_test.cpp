// fw::CycleBus: the cycle needs only the concept, not CANopen. A second, minimal model of
// it (no frames, no port: the test sets the devices' states directly) runs the whole
// phase machine: enable, the run with the law, the command batch, a fault to the safe
// phase. hal::canopen::Master is the other model (every other cycle test).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "flexarm/fw/cycle.hpp"
#include "flexarm/hal/clock.hpp"
#include "flexarm/hal/units.hpp"

using namespace flexarm;
namespace co = flexarm::hal::canopen;

namespace {
constexpr std::uint64_t kMs = 1'000'000;
constexpr std::uint64_t kUs = 1'000;

enum class Goal : std::uint8_t { kNone, kEnabled, kDisabled, kQuickStop };

/// A node as the cycle sees it: heartbeat, feedback and EMCY counters.
struct ModelNode {
  explicit ModelNode(co::NodeId id) : hb(id, co::kHeartbeatConsumer_ms * co::kNsPerMs) {}
  hal::monitor::HeartbeatConsumer hb;
  std::uint64_t fb = 0;
  std::uint64_t emcy = 0;
  co::Emcy last{};
  [[nodiscard]] const hal::monitor::HeartbeatConsumer& heartbeat() const { return hb; }
  [[nodiscard]] std::uint64_t feedback_count() const { return fb; }
  [[nodiscard]] std::uint64_t emcy_count() const { return emcy; }
  [[nodiscard]] const co::Emcy& last_emcy() const { return last; }
};
struct ModelDrive : ModelNode {
  using ModelNode::ModelNode;
  hal::JointDriveState st{};
  Goal goal = Goal::kNone;
  std::int16_t torque = 0;
  [[nodiscard]] hal::JointDriveState evaluate(std::uint64_t now) const {
    hal::JointDriveState s = st;
    s.usable = s.has_feedback && hb.operational(now) && s.state == hal::cia402::State::kOperationEnabled;
    return s;
  }
  [[nodiscard]] const hal::JointDriveState& latest() const { return st; }
  bool set_target_torque(std::int16_t t) {
    torque = t;
    return true;
  }
  void enable() { goal = Goal::kEnabled; }
  void disable() { goal = Goal::kDisabled; }
  void quick_stop() { goal = Goal::kQuickStop; }
};
struct ModelGauge : ModelNode {
  using ModelNode::ModelNode;
  hal::StrainGaugeState st{};
  [[nodiscard]] hal::StrainGaugeState evaluate(std::uint64_t now) const {
    hal::StrainGaugeState s = st;
    s.usable = s.has_sample && hb.operational(now);
    return s;
  }
  [[nodiscard]] const hal::StrainGaugeState& latest() const { return st; }
  [[nodiscard]] std::uint64_t sensor_faults() const { return 0; }
};
static_assert(hal::JointDrive<ModelDrive> && hal::StrainGauge<ModelGauge>);

/// The bus: the devices of the node table, the batches counted, the torques recorded.
struct ModelBus {
  std::array<ModelDrive, co::kDriveCount> drives{ModelDrive{1}, ModelDrive{2}, ModelDrive{3}};
  ModelGauge g{co::kGaugeNodeId};
  std::uint64_t syncs = 0;
  std::uint64_t frames = 0;       ///< "frames" the devices got (answer())
  std::uint64_t frames_read = 0;  ///< of them, handed over by receive()
  std::size_t batch = 0;
  std::vector<std::array<std::int16_t, co::kDriveCount>> commands;

  ModelDrive& drive(std::size_t i) { return drives[i]; }
  [[nodiscard]] const ModelDrive& drive(std::size_t i) const { return drives[i]; }
  ModelGauge& gauge() { return g; }
  [[nodiscard]] const ModelGauge& gauge() const { return g; }
  std::size_t send_sync(std::uint64_t /*t*/) {
    ++syncs;
    batch = 1;
    return 1;
  }
  [[nodiscard]] bool sync_sent() const { return true; }
  [[nodiscard]] std::size_t last_batch_size() const { return batch; }
  std::size_t receive() {
    const auto n = static_cast<std::size_t>(frames - frames_read);
    frames_read = frames;
    return n;
  }
  std::size_t send_commands(std::uint64_t /*t*/) {
    std::array<std::int16_t, co::kDriveCount> c{};
    for (std::size_t i = 0; i < c.size(); ++i) c[i] = drives[i].torque;
    commands.push_back(c);
    batch = c.size();
    return c.size();
  }
  [[nodiscard]] std::uint64_t node_frames() const { return frames; }
  [[nodiscard]] std::uint64_t foreign_syncs() const { return 0; }
  [[nodiscard]] std::uint64_t foreign_nmt() const { return 0; }
  [[nodiscard]] std::uint8_t foreign_nmt_node() const { return 0; }
  [[nodiscard]] hal::CanBusState bus_state() { return hal::CanBusState::kErrorActive; }
  [[nodiscard]] hal::CanPortCounters port_counters() const { return {}; }

  /// Every node answers the SYNC at t (at t + 100 us): heartbeat, feedback, the drive's
  /// CiA 402 state following its goal.
  void answer(std::uint64_t t, const fw::Vec3<double>& q_rad) {
    const std::uint64_t at = t + 100 * kUs;
    for (std::size_t i = 0; i < drives.size(); ++i) {
      auto& d = drives[i];
      d.hb.on_heartbeat({d.hb.node, co::NmtState::kOperational}, at);
      if (d.st.state != hal::cia402::State::kFault) {
        d.st.state = d.goal == Goal::kEnabled     ? hal::cia402::State::kOperationEnabled
                     : d.goal == Goal::kQuickStop ? hal::cia402::State::kQuickStopActive
                                                  : hal::cia402::State::kSwitchOnDisabled;
      }
      d.st.position_counts =
          static_cast<std::int32_t>(std::lround(q_rad[static_cast<int>(i)] / hal::units::kRadPerCount));
      d.st.velocity_lsb = 0;
      d.st.has_feedback = true;
      d.st.feedback_t_ns = at;
      ++d.fb;
      frames += 2;
    }
    g.hb.on_heartbeat({g.hb.node, co::NmtState::kOperational}, at);
    g.st.deflection_lsb = 0;
    g.st.has_sample = true;
    g.st.t_ns = at;
    ++g.fb;
    frames += 2;
  }
};

/// A type that is no bus: it cannot send the command batch.
struct NoCommands {
  ModelDrive& drive(std::size_t i);
  [[nodiscard]] const ModelDrive& drive(std::size_t i) const;
  ModelGauge& gauge();
  [[nodiscard]] const ModelGauge& gauge() const;
  std::size_t send_sync(std::uint64_t t);
  [[nodiscard]] bool sync_sent() const;
  [[nodiscard]] std::size_t last_batch_size() const;
  std::size_t receive();
  [[nodiscard]] std::uint64_t node_frames() const;
  [[nodiscard]] std::uint64_t foreign_syncs() const;
  [[nodiscard]] std::uint64_t foreign_nmt() const;
  [[nodiscard]] std::uint8_t foreign_nmt_node() const;
  [[nodiscard]] hal::CanBusState bus_state();
  [[nodiscard]] hal::CanPortCounters port_counters() const;
};

static_assert(fw::CycleBus<ModelBus>);
static_assert(fw::CycleBus<hal::canopen::Master>);
static_assert(!fw::CycleBus<NoCommands>);

struct ModelRun {
  hal::ManualClock clock;
  ModelBus bus;
  fw::CycleConfig<double> cfg{};
  fw::BasicCycle<double, ModelBus> cycle{bus, clock, cfg};
  std::uint64_t t = 10 * kMs;
  const fw::CycleReport<double>& step() {
    clock.set_ns(t);
    cycle.begin(t);
    bus.answer(t, cfg.scenario.q0_rad);
    clock.set_ns(t + 200 * kUs);
    cycle.poll();
    const auto& rep = cycle.finish();
    t = cycle.next_start_ns();
    return rep;
  }
};
}  // namespace

TEST(CycleBus, MinimalModelRunsTheLawAndSendsItsTorques) {
  ModelRun r;
  r.cycle.enable();
  for (const auto& d : r.bus.drives) EXPECT_EQ(d.goal, Goal::kEnabled);
  // The first cycle: the drives reach operation enabled with this SYNC's answer, and the
  // law runs in the same cycle.
  for (int k = 0; k < 20; ++k) {
    const auto& rep = r.step();
    ASSERT_EQ(rep.phase, fw::CyclePhase::kRunning) << k;
    ASSERT_TRUE(rep.law_ran);
    EXPECT_EQ(rep.arrived_mask, co::kAllArrivedMask);
    ASSERT_FALSE(r.bus.commands.empty());
    // The command batch of this cycle carries this cycle's law output.
    for (std::size_t i = 0; i < co::kDriveCount; ++i) {
      EXPECT_EQ(r.bus.commands.back()[i], fw::torque_permille(rep.out.tau_Nm[static_cast<int>(i)])) << k << " " << i;
    }
  }
  EXPECT_EQ(r.cycle.run_cycles(), 20u);
  EXPECT_EQ(r.bus.syncs, 20u);
  EXPECT_FALSE(r.cycle.faulted());
}

TEST(CycleBus, MinimalModelDriveFaultGoesSafeNamingTheNode) {
  ModelRun r;
  r.cycle.enable();
  for (int k = 0; k < 5; ++k) r.step();
  ASSERT_EQ(r.cycle.phase(), fw::CyclePhase::kRunning);
  r.bus.drives[1].st.state = hal::cia402::State::kFault;
  const auto& rep = r.step();
  EXPECT_EQ(rep.phase, fw::CyclePhase::kSafe);
  EXPECT_EQ(r.cycle.fault().cause, fw::FaultCause::kDriveFault);
  EXPECT_EQ(r.cycle.fault().node, 2);
  for (const auto& d : r.bus.drives) EXPECT_EQ(d.goal, Goal::kQuickStop);
  for (const std::int16_t tq : r.bus.commands.back()) EXPECT_EQ(tq, 0);
}

// The law's state is prepared at enable() (control_prepare: the scenario and the plan) and
// completed in the first running cycle (control_start: the path starts at the model's
// tip): the same state, bit for bit, as control_init on the first measurement.
TEST(CycleBus, PreparedAtEnableStartedInTheFirstRunningCycleIsControlInit) {
  ModelRun r;
  r.cycle.enable();
  const fw::ControllerState<double> prepared = fw::control_prepare(r.cfg.scenario);
  EXPECT_EQ(r.cycle.controller().plan.c, prepared.plan.c);
  EXPECT_EQ(r.cycle.controller().plan_end_s, prepared.plan_end_s);
  const auto& rep = r.step();
  ASSERT_TRUE(rep.law_ran);
  // control_step moves the plan and the mode, not the path: compare what control_init sets.
  const fw::ControllerState<double> init = fw::control_init(r.cfg.arm, r.cfg.scenario, rep.meas);
  EXPECT_EQ(r.cycle.controller().path.start_m, init.path.start_m);
  EXPECT_EQ(r.cycle.controller().path.length_m, init.path.length_m);
  EXPECT_EQ(r.cycle.controller().plan_end_s, init.plan_end_s);
}

// Fixed point: a plan that saturates at enable() is the law's fault at once (safe phase,
// kArithmeticOverflow), not lost because the first running cycle clears the status.
TEST(CycleBus, FixedPlanOverflowAtEnableIsALawFault) {
  using X = fw::FixedPoint;
  hal::ManualClock clock;
  ModelBus bus;
  fw::CycleConfig<X> cfg{};
  cfg.scenario.duration_s = fw::Time_s<X>(0.001);  // 10 / T^3 = 1e10: far past the plan's format
  fw::BasicCycle<X, ModelBus> cycle{bus, clock, cfg};
  cycle.enable();
  EXPECT_EQ(cycle.phase(), fw::CyclePhase::kSafe);
  EXPECT_EQ(cycle.fault().cause, fw::FaultCause::kControlLaw);
  EXPECT_EQ(cycle.fault().law, fw::Fault::kArithmeticOverflow);
  // The default scenario plans without saturating: the walk to operation enabled starts.
  fw::CycleConfig<X> ok_cfg{};
  fw::BasicCycle<X, ModelBus> ok{bus, clock, ok_cfg};
  ok.enable();
  EXPECT_EQ(ok.phase(), fw::CyclePhase::kEnabling);
}
