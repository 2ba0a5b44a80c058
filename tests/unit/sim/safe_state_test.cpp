// After a fault, flexarm-ctl's loop says per drive whether the safe state was confirmed
// (ctl::LoopResult::safe, flexarm-ctl exit 4 when not all were). In process: the
// controller loop against the emulated bus, and an NMT command "from another master"
// put on both sides of the in-memory bus after a number of SYNCs.
#include <gtest/gtest.h>

#include <memory>
#include <optional>
#include <string>

#include "flexarm/ctl/ctl_loop.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/memory_can_port.hpp"
#include "flexarm/plant/nodes/emulated_bus.hpp"
#include "flexarm/sim/config.hpp"

namespace flexarm {
namespace {

namespace co = hal::canopen;
namespace c4 = hal::cia402;
using Port = hal::MemoryCanPort<1024>;

/// The controller's waits run the plant; after `at_sync` SYNCs `inject` reaches both.
class InjectingPlatform final : public ctl::Platform {
 public:
  InjectingPlatform(Port& ctl, Port& plant, plant::nodes::EmulatedBus& bus, std::uint64_t at_sync, hal::CanFrame inject)
      : ctl_(ctl), plant_(plant), bus_(bus), at_sync_(at_sync), inject_(inject) {}
  [[nodiscard]] std::uint64_t wall_ns() const override { return w_; }
  bool wait_readable(std::uint64_t timeout_ns) override {
    std::size_t n = 0;
    while (auto f = ctl_.take_tx()) {
      plant_.inject_at(*f, w_);
      if (f->id == co::cob::kSync) ++syncs_;
    }
    if (!injected_ && syncs_ >= at_sync_) {
      injected_ = true;
      plant_.inject_at(inject_, w_);
      ctl_.inject_at(inject_, w_);
      ++n;
    }
    bus_.service(w_);
    while (auto f = plant_.take_tx()) {
      ctl_.inject_at(*f, w_);
      ++n;
    }
    w_ += n > 0 ? 1000 : timeout_ns;
    return n > 0;
  }
  void sleep_until(std::uint64_t abs_ns) override { w_ = abs_ns > w_ ? abs_ns : w_; }
  [[nodiscard]] bool stop_requested() const override { return false; }
  bool injected_ = false;

 private:
  Port& ctl_;
  Port& plant_;
  plant::nodes::EmulatedBus& bus_;
  std::uint64_t at_sync_;
  hal::CanFrame inject_;
  std::uint64_t syncs_ = 0;
  std::uint64_t w_ = 0;
};

struct Outcome {
  ctl::LoopResult loop;
  std::array<c4::State, 3> plant_states{};
};

std::optional<Outcome> run_with(const hal::CanFrame& inject) {
  hal::ManualClock unused;
  auto ctl_port = std::make_unique<Port>(unused);
  auto plant_port = std::make_unique<Port>(unused);
  plant::nodes::BusConfig bc;
  bc.node.enforce_sync_window = false;
  auto created = plant::nodes::EmulatedBus::create(*plant_port, bc);
  if (!created) return std::nullopt;
  sim::SimConfig cfg = sim::make_config(sim::Profile::kRobust);
  sim::apply_toml_file(cfg, sim::resolve_scenario_path("fig7-com"));
  sim::apply_set(cfg, "scenario.duration_s=0.6");
  sim::apply_set(cfg, "scenario.hold_s=0");
  sim::apply_set(cfg, "scenario.path_length_m=0.005");
  // Enabling ends ~101 SYNCs after NMT start: the injection hits a running controller.
  InjectingPlatform platform(*ctl_port, *plant_port, *created.bus, 200, inject);
  ctl::LoopConfig lc;
  Outcome o{ctl::run_controller(*ctl_port, platform, cfg, lc), {}};
  EXPECT_TRUE(platform.injected_);
  for (std::size_t i = 0; i < 3; ++i) o.plant_states[i] = created.bus->drive(i).cia402_state();
  return o;
}

hal::CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> b) {
  hal::CanFrame f{};
  f.id = id;
  f.len = static_cast<std::uint8_t>(b.size());
  std::size_t i = 0;
  for (auto x : b) f.data[i++] = x;
  return f;
}

TEST(SafeState, AStoppedDriveCannotConfirmAndIsNamed) {
  if (!sim::mujoco_available()) GTEST_SKIP() << "MuJoCo plant not built in";
  const auto o = run_with(frame(co::cob::kNmt, {0x02, 0x03}));  // NMT stop node 3
  ASSERT_TRUE(o);
  ASSERT_TRUE(o->loop.started);
  ASSERT_TRUE(o->loop.faulted);
  EXPECT_EQ(o->loop.fault.cause, fw::FaultCause::kForeignMaster);
  EXPECT_EQ(o->loop.fault.node, 3);
  EXPECT_GT(o->loop.run_cycles, 50u);  // the controller was running
  EXPECT_GE(o->loop.safe_cycles, fw::kSafeMinCycles);
  EXPECT_TRUE(o->loop.safe[0].confirmed);
  EXPECT_TRUE(o->loop.safe[1].confirmed);
  EXPECT_TRUE(o->loop.safe[0].reported_after_fault);
  EXPECT_FALSE(o->loop.safe[2].confirmed);  // stopped: no PDO, last statusword "enabled"
  EXPECT_EQ(o->loop.safe[2].last_state, c4::State::kOperationEnabled);
  EXPECT_FALSE(o->loop.safe_confirmed());
  EXPECT_EQ(ctl::safe_state_text(o->loop.safe),
            "confirmed by drives 1, 2; NOT confirmed by drive 3 (last statusword: operation enabled)");
  // The drive itself took its 0x6007 action (3, quick stop, set at start-up) on NMT stop.
  EXPECT_NE(o->plant_states[2], c4::State::kOperationEnabled);
}

TEST(SafeState, EveryDriveConfirmsAfterAForeignSync) {
  if (!sim::mujoco_available()) GTEST_SKIP() << "MuJoCo plant not built in";
  const auto o = run_with(frame(co::cob::kSync, {0x05}));
  ASSERT_TRUE(o);
  ASSERT_TRUE(o->loop.faulted);
  EXPECT_EQ(o->loop.fault.cause, fw::FaultCause::kForeignMaster);
  EXPECT_TRUE(o->loop.safe_confirmed());
  for (const auto& d : o->loop.safe) {
    EXPECT_TRUE(d.reported_after_fault);
    EXPECT_NE(d.last_state, c4::State::kOperationEnabled);
  }
  EXPECT_EQ(ctl::safe_state_text(o->loop.safe), "confirmed by drives 1, 2, 3");
}

TEST(SafeState, UnknownStateIsNotConfirmed) {
  std::array<hal::JointDriveState, 3> ds{};
  ds[0].state = c4::State::kQuickStopActive;
  ds[0].status_t_ns = 5;
  ds[1].state = c4::State::kFault;
  ds[1].status_t_ns = 1;
  const auto s = ctl::safe_state_of(ds, 3);
  EXPECT_TRUE(s[0].confirmed);
  EXPECT_TRUE(s[0].reported_after_fault);
  EXPECT_TRUE(s[1].confirmed);
  EXPECT_FALSE(s[1].reported_after_fault);
  EXPECT_FALSE(s[2].confirmed);
  EXPECT_EQ(ctl::safe_state_text(s), "confirmed by drives 1, 2; NOT confirmed by drive 3 (no statusword)");
}

}  // namespace
}  // namespace flexarm
