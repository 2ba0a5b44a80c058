// flexarm-sim --transport canopen (see canopen_run.hpp).
#include "flexarm/sim/canopen_run.hpp"

#include <chrono>
#include <memory>

#include "flexarm/ctl/ctl_loop.hpp"
#include "flexarm/hal/memory_can_port.hpp"
#include "flexarm/plant/nodes/emulated_bus.hpp"

namespace flexarm::sim {
namespace {

namespace pn = plant::nodes;
using Port = hal::MemoryCanPort<1024>;

/// Waiting = running the emulated plant; the wall clock is virtual.
class InProcessPlatform final : public ctl::Platform {
 public:
  InProcessPlatform(Port& ctl_port, Port& plant_port, std::uint64_t response_ns)
      : ctl_(ctl_port), plant_(plant_port), response_ns_(response_ns) {}
  void attach(pn::EmulatedBus& bus) { bus_ = &bus; }

  [[nodiscard]] std::uint64_t wall_ns() const override { return w_; }
  bool wait_readable(std::uint64_t timeout_ns) override {
    if (exchange() > 0) {
      w_ += response_ns_;
      return true;
    }
    w_ += timeout_ns;  // nothing came: the whole timeout passes
    return exchange() > 0;
  }
  void sleep_until(std::uint64_t abs_ns) override {
    if (abs_ns > w_) w_ = abs_ns;
  }
  [[nodiscard]] bool stop_requested() const override { return false; }

 private:
  /// Controller -> plant, plant runs, plant -> controller. Returns the frames delivered
  /// to the controller.
  std::size_t exchange() {
    while (auto f = ctl_.take_tx()) plant_.inject_at(*f, w_);
    bus_->service(w_);
    std::size_t n = 0;
    while (auto f = plant_.take_tx()) {
      ctl_.inject_at(*f, w_);
      ++n;
    }
    return n;
  }

  Port& ctl_;
  Port& plant_;
  pn::EmulatedBus* bus_ = nullptr;
  std::uint64_t response_ns_;
  std::uint64_t w_ = 0;
};

/// Pairs every recorded sample with the plant's truth of that SYNC.
class TruthPairing final : public ctl::SampleObserver {
 public:
  TruthPairing(const pn::EmulatedBus& bus, CanopenResult& res, bool keep) : bus_(bus), res_(res), keep_(keep) {}
  void sample(const Sample& x) override {
    const pn::TruthSample& ts = bus_.last_sample();
    if (first_) {
      res_.run_start_sync = ts.index;
      first_ = false;
    }
    if (!keep_) return;
    TruthRow r;
    r.t_s = x.t_s;
    r.base_x_m = ts.state.base_x_m;
    r.base_v_m_s = ts.state.base_v_m_s;
    r.base_a_m_s2 = ts.base_a_m_s2;
    r.q_rad = ts.state.q_rad;
    r.qd_rad_s = ts.state.qd_rad_s;
    res_.truth.push_back(r);
  }

 private:
  const pn::EmulatedBus& bus_;
  CanopenResult& res_;
  bool keep_;
  bool first_ = true;
};

}  // namespace

CanopenResult run_canopen(const SimConfig& cfg, const CanopenOptions& opt) {
  const auto wall0 = std::chrono::steady_clock::now();
  CanopenResult res;
  // Two ports on one in-memory "bus"; their own clocks are unused (inject_at stamps).
  hal::ManualClock unused;
  auto ctl_port = std::make_unique<Port>(unused);
  auto plant_port = std::make_unique<Port>(unused);

  // flexarm-plant's lock-step configuration: SYNC window off, default sensors (noise-free,
  // protocol resolution), default reaction time and model; q0 from the scenario.
  pn::BusConfig bc;
  bc.mode = pn::StepMode::kLockStep;
  bc.period_ns = control_period_ns(cfg);  // the controller's period (0x1006)
  for (std::size_t i = 0; i < 3; ++i) bc.q0_rad[i] = cfg.scenario.q0_rad[static_cast<int>(i)];
  bc.base_x0_m = 0.0;
  bc.node.enforce_sync_window = false;
  bc.truth_csv = opt.truth_csv;
  auto created = pn::EmulatedBus::create(*plant_port, bc);
  if (!created) {
    res.run.error = created.error;
    return res;
  }
  pn::EmulatedBus& bus = *created.bus;
  InProcessPlatform platform(*ctl_port, *plant_port, opt.response_ns);
  platform.attach(bus);

  ctl::LoopConfig lc;
  lc.lockstep = true;
  lc.plant_name = "mujoco behind emulated CANopen nodes (in-process, lock-step)";
  lc.transport_name = std::string(transport_name(TransportKind::kCanopen));
  TruthPairing pairing(bus, res, opt.keep_truth);
  ctl::LoopResult loop = ctl::run_controller(*ctl_port, platform, cfg, lc, &pairing);
  const std::string truth_error = bus.close_truth();
  res.cycles = loop.cycles;
  res.run_cycles = loop.run_cycles;
  res.incomplete_cycles = loop.incomplete_cycles;
  res.overruns = loop.overruns;
  res.syncs = bus.stats().syncs;
  res.virtual_wall_s = static_cast<double>(platform.wall_ns()) * 1e-9;
  if (!loop.started) {
    res.run.error = "start-up failed: " + ctl::startup_text(loop.startup_error);
    return res;
  }
  res.run = std::move(loop.run);
  if (!truth_error.empty()) res.run.error = truth_error;
  // summary wall_s: the real time this took (the loop measured the virtual wall clock).
  res.run.summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace flexarm::sim
