// The controller loop shared by flexarm-ctl and flexarm-sim --transport canopen
// (see include/flexarm/ctl/ctl_loop.hpp).
#include "flexarm/ctl/ctl_loop.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <memory>

#include "flexarm/fw/lockstep_runner.hpp"
#include "flexarm/fw/params_convert.hpp"
#include "flexarm/fw/raw_units.hpp"
#include "flexarm/fw/run_end.hpp"
#include "flexarm/fw/scalar.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/clock.hpp"
#include "flexarm/sim/fold_planner.hpp"
#include "flexarm/sim/metrics.hpp"

namespace flexarm::ctl {
namespace {

/// Safe phase: wall-clock wait per cycle for the drives' answers (nothing is recorded any
/// more, so this is not a lock-step bound: a slow answer only ends the phase sooner).
/// With fw::kSafeMaxCycles it bounds the safe phase: <= 50 x 20 ms of waiting.
constexpr std::uint64_t kSafeWait_ns = 20 * hal::canopen::kNsPerMs;

/// Real time: the platform's wall clock as a hal::Clock, read once per cycle (docs/hil.md
/// "System-call budget"). Between reads it returns a lower bound of the time: the slot
/// the cycle woke for, or the newest kernel receive stamp. The one read is the first
/// now_ns() after the command batch went out (CycleCommandPort::send), which is the end
/// time Cycle::finish() checks for an overrun. Start-up refreshes it at every step.
class CycleClock final : public hal::Clock {
 public:
  explicit CycleClock(const Platform& p) : p_(p) {}
  [[nodiscard]] std::uint64_t now_ns() const override {
    if (stale_) {
      t_ = std::max(t_, p_.wall_ns());
      stale_ = false;
    }
    return t_;
  }
  void refresh() { stale_ = true; }
  void at_least(std::uint64_t t_ns) { t_ = std::max(t_, t_ns); }

 private:
  const Platform& p_;
  mutable std::uint64_t t_ = 0;
  mutable bool stale_ = true;
};

/// Real time: advances the CycleClock from receive stamps, refreshes it after a command
/// batch (RPDO1/RPDO2), and keeps the newest receive stamp of the cycle (compute time).
class CycleCommandPort final : public hal::CanPort {
 public:
  CycleCommandPort(hal::CanPort& inner, CycleClock& clock) : inner_(inner), clock_(clock) {}
  std::size_t send(std::span<const hal::CanFrame> frames) override {
    const std::size_t n = inner_.send(frames);
    for (const hal::CanFrame& f : frames) {
      if (f.id > hal::canopen::cob::kRpdo1 && f.id < hal::canopen::cob::kRpdo2 + 0x80) {
        clock_.refresh();
        break;
      }
    }
    return n;
  }
  std::size_t receive(std::span<hal::RxFrame> out) override {
    const std::size_t n = inner_.receive(out);
    for (std::size_t i = 0; i < n; ++i) newest_rx_ns_ = std::max(newest_rx_ns_, out[i].t_ns);
    clock_.at_least(newest_rx_ns_);
    return n;
  }
  [[nodiscard]] hal::CanBusState bus_state() override { return inner_.bus_state(); }
  [[nodiscard]] hal::CanPortCounters counters() const override { return inner_.counters(); }
  [[nodiscard]] std::uint64_t newest_rx_ns() const { return newest_rx_ns_; }

 private:
  hal::CanPort& inner_;
  CycleClock& clock_;
  std::uint64_t newest_rx_ns_ = 0;
};

/// Lock-step: received frames get the simulated time, so every monitor runs on one time base.
using fw::RestampPort;

template <class S>
LoopResult run_controller_as(hal::CanPort& port_in, Platform& platform, const sim::SimConfig& cfg,
                             const LoopConfig& lc, const SampleHook& hook);

}  // namespace

fw::StartupParams startup_params(const sim::SimConfig& cfg) {
  // The CiA values of docs/can-protocol.md in both modes: in lock-step every node-side
  // monitor runs on simulated time too (flexarm-plant: one period per SYNC), so a slow
  // machine is never a fault there.
  fw::StartupParams sp{};
  sp.reset_communication = true;
  sp.max_torque_permille = fw::max_torque_permille_for(cfg.control.torque_limit_Nm);  // 0x6072 = the law's limit
  return sp;
}

template <class S>
fw::CycleConfig<S> cycle_config(const sim::SimConfig& cfg, bool lockstep) {
  fw::CycleConfig<S> cc{};
  cc.arm = fw::convert_params<S>(cfg.arm);
  cc.control = fw::convert_params<S>(cfg.control);
  cc.scenario = fw::convert_params<S>(cfg.scenario);
  cc.period_ns = sim::control_period_ns(cfg);
  cc.lockstep = lockstep;
  return cc;
}
template fw::CycleConfig<double> cycle_config<double>(const sim::SimConfig&, bool);
template fw::CycleConfig<float> cycle_config<float>(const sim::SimConfig&, bool);
template fw::CycleConfig<fw::FixedPoint> cycle_config<fw::FixedPoint>(const sim::SimConfig&, bool);

LoopResult run_controller(hal::CanPort& port_in, Platform& platform, const sim::SimConfig& cfg_in, const LoopConfig& lc,
                          const SampleHook& hook) {
  // scenario.fold_planner: plan the folds on the controller's own model before the motion
  // (sim/fold_planner.hpp); any other scenario passes unchanged.
  const sim::SimConfig cfg = sim::with_fold_plan(cfg_in);
  switch (cfg.scalar) {
    case sim::ScalarKind::kFloat: return run_controller_as<float>(port_in, platform, cfg, lc, hook);
    case sim::ScalarKind::kFixed: return run_controller_as<fw::FixedPoint>(port_in, platform, cfg, lc, hook);
    case sim::ScalarKind::kDouble: break;
  }
  return run_controller_as<double>(port_in, platform, cfg, lc, hook);
}

namespace {

template <class S>
LoopResult run_controller_as(hal::CanPort& port_in, Platform& platform, const sim::SimConfig& cfg,
                             const LoopConfig& lc, const SampleHook& hook) {
  LoopResult res;
  const bool lockstep = lc.lockstep;
  CycleClock wall(platform);
  hal::ManualClock simclock;
  const hal::Clock& clock = lockstep ? static_cast<const hal::Clock&>(simclock) : wall;
  RestampPort restamp(port_in, simclock);
  CycleCommandPort rtport(port_in, wall);
  hal::CanPort& port = lockstep ? static_cast<hal::CanPort&>(restamp) : rtport;

  fw::CycleConfig<S> cc = cycle_config<S>(cfg, lockstep);
  fw::StartupParams sp = startup_params(cfg);
  cc.feedback_deadline_ns = lc.deadlines.feedback_deadline_ns;
  sp.heartbeat_consumer_ms = lc.deadlines.heartbeat_consumer_ms;
  sp.rpdo_deadline_ms = lc.deadlines.rpdo_deadline_ms;
  auto cycle = std::make_unique<fw::Cycle<S>>(port, clock, cc);
  auto& master = cycle->master();
  if (lc.deadlines.heartbeat_consumer_ms != hal::canopen::kHeartbeatConsumer_ms) {
    master.set_heartbeat_timeout_ns(std::uint64_t{lc.deadlines.heartbeat_consumer_ms} * hal::canopen::kNsPerMs);
  }
  const std::uint64_t wall0 = platform.wall_ns();

  // ---------------------------------------------------------------- start-up
  // Lock-step: one simulated millisecond per step; each step waits for the answer the
  // sequencer is waiting for (boot-up, SDO response) up to the plant timeout. Only when
  // nothing came that long does simulated time jump by the wall time that passed, so the
  // sequencer's own timeouts (SDO 50 ms, boot 5 s) name the silent node.
  fw::Startup startup(master, sp);
  fw::Startup::Status ss = fw::Startup::Status::kBusy;
  for (;;) {
    master.send_heartbeat(clock.now_ns());  // boot-up, then heartbeats; SYNC starts with the cycle
    master.receive();
    ss = startup.poll(clock.now_ns());
    if (ss != fw::Startup::Status::kBusy || platform.stop_requested()) break;
    if (lockstep) {
      if (!platform.wait_readable(lc.plant_timeout_ns)) simclock.advance_ns(lc.plant_timeout_ns);
      simclock.advance_ns(hal::canopen::kNsPerMs);
    } else {
      platform.wait_readable(hal::canopen::kNsPerMs);
      wall.refresh();
    }
  }
  if (ss != fw::Startup::Status::kDone) {
    if (platform.stop_requested()) res.interrupted = true;
    else res.startup_error = startup.error();
    return res;
  }
  res.started = true;

  // ---------------------------------------------------------------- cycles
  std::uint64_t t = lockstep ? ((simclock.now_ns() / cc.period_ns) + 1) * cc.period_ns
                             : ((platform.wall_ns() / cc.period_ns) + 2) * cc.period_ns;
  cycle->enable();
  sim::RunRecorder rec(cfg, lc.plant_name, lc.transport_name);

  for (;;) {
    if (platform.stop_requested() && !cycle->faulted()) cycle->external_fault(fw::FaultCause::kStopRequested);
    const std::uint64_t calls0 = platform.kernel_calls();
    const std::uint64_t rx0 = rtport.newest_rx_ns();
    if (!lockstep) {
      platform.sleep_until(t);
      wall.at_least(t);
    } else {
      simclock.set_ns(t);
    }
    // Real time: latency from the slot (no clock read at the wake-up).
    const std::uint64_t w_sync = lockstep ? platform.wall_ns() : t;
    // Lock-step: the whole cycle waits for the plant at most plant_timeout_ns of wall
    // clock (a bound only a dead plant reaches); the cycle itself decides what an
    // incomplete cycle means (fw::CycleConfig::lockstep). In the safe phase nothing is
    // recorded any more: each cycle waits at most kSafeWait for the drives' answer.
    const std::uint64_t bound = cycle->phase() == fw::CyclePhase::kSafe ? kSafeWait_ns : lc.plant_timeout_ns;
    const auto& rep = cycle->run_once(t, [&](std::uint64_t deadline) {
      const std::uint64_t now = lockstep ? platform.wall_ns() : wall.now_ns();
      if (platform.stop_requested()) {
        if (!cycle->faulted()) cycle->external_fault(fw::FaultCause::kStopRequested);
        return false;
      }
      if (lockstep) {
        const std::uint64_t spent = now - w_sync;
        if (spent >= bound) return false;
        platform.wait_readable(bound - spent);
        return true;
      }
      if (now >= deadline) return false;
      // A wait that timed out ended at the deadline or later: that is the time now.
      if (!platform.wait_readable(deadline - now)) wall.at_least(deadline);
      return true;
    });
    const std::uint64_t w_end = lockstep ? platform.wall_ns() : wall.now_ns();
    res.latency_ns.push_back(w_end - w_sync);
    if (rep.phase != fw::CyclePhase::kSafe) {  // enabling, running, stopping: the 1 kHz path
      const std::uint64_t calls = platform.kernel_calls() - calls0;
      res.syscalls_per_cycle.push_back(static_cast<std::uint32_t>(std::min<std::uint64_t>(calls, UINT32_MAX)));
      if (!lockstep && rtport.newest_rx_ns() > rx0 && w_end >= rtport.newest_rx_ns()) {
        res.compute_ns.push_back(w_end - rtport.newest_rx_ns());
      }
    }
    if (rep.law_ran) {
      const auto& st = cycle->controller();
      if (cycle->run_cycles() == 1) rec.begin(st);
      // The drives apply the previous cycle's command during this period.
      const sim::Joint3 applied = rec.last_commanded();
      // The recorded time, in double from the cycle's clock: rep.t_s for S = double; a
      // float run records the same times as a double run, not its float t_s.
      const double t_s = fw::time_s<double>(rep.t_start_ns - cycle->run_t0_ns());
      const sim::Sample& x = rec.record(t_s, rep.meas, rep.out, st, applied);
      if (hook) hook(x);
      if (fw::hold_is_over(x.t_s, cfg.scenario.duration_s, st.plan, cfg.hold_s, cfg.control_period_s)) {
        cycle->request_stop();
      }
    }
    if (cycle->phase() == fw::CyclePhase::kStopped || cycle->safe_complete()) break;
    t = cycle->next_start_ns();
  }
  master.nmt(hal::canopen::NmtCommand::kEnterPreOperational, 0);

  for (std::size_t i = 0; i < 3; ++i) res.rx_rejected += master.drive(i).stats().rejected();
  res.rx_rejected += master.gauge().stats().rejected();
  res.rx_unknown = master.unknown().accepted + master.unknown().rejected();
  if (cycle->faulted()) {
    rec.set_fault(fault_text(cycle->fault(), lc.ifname),
                  static_cast<double>(cycle->fault().t_ns - cycle->run_t0_ns()) * 1e-9);
  }
  res.run = rec.finish(cycle->controller(), static_cast<double>(platform.wall_ns() - wall0) * 1e-9);
  res.cycles = cycle->cycles();
  res.run_cycles = cycle->run_cycles();
  res.overruns = cycle->overruns();
  res.skipped_slots = cycle->skipped_slots();
  res.incomplete_cycles = cycle->incomplete_cycles();
  res.safe_cycles = cycle->safe_cycles();
  res.faulted = cycle->faulted();
  res.fault = cycle->fault();
  if (res.faulted) {
    std::array<hal::JointDriveState, 3> ds{};
    for (std::size_t i = 0; i < 3; ++i) ds[i] = master.drive(i).evaluate(clock.now_ns());
    res.safe = safe_state_of(ds, res.fault.t_ns);
  }
  res.plant_timeout = res.fault.cause == fw::FaultCause::kPlantNotAnswering;
  return res;
}

}  // namespace

std::string fault_text(const fw::CycleFault& f, const std::string& ifname) {
  std::string s = fw::fault_cause_message(f.cause);
  const bool bus = f.cause == fw::FaultCause::kInterfaceDown || f.cause == fw::FaultCause::kBusOff ||
                   f.cause == fw::FaultCause::kBusErrorPassive;
  if (bus && !ifname.empty()) s += " on " + ifname;
  if (f.node != 0) s = "node " + std::to_string(f.node) + ": " + s;
  if (f.cause == fw::FaultCause::kControlLaw) s += std::string(" (") + fw::fault_message(f.law) + ")";
  if (f.cause == fw::FaultCause::kEmcy || (f.cause == fw::FaultCause::kGaugeSensorFault && f.emcy_code != 0)) {
    char b[32];
    std::snprintf(b, sizeof b, " code 0x%04X", f.emcy_code);
    s += b;
  }
  return s;
}

std::array<DriveSafeState, 3> safe_state_of(const std::array<hal::JointDriveState, 3>& drives,
                                            std::uint64_t fault_t_ns) {
  std::array<DriveSafeState, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) {
    const auto s = drives[i].state;
    out[i].last_state = s;
    out[i].confirmed = s != hal::cia402::State::kUnknown && s != hal::cia402::State::kOperationEnabled;
    out[i].reported_after_fault = s != hal::cia402::State::kUnknown && drives[i].status_t_ns >= fault_t_ns;
  }
  return out;
}

std::string safe_state_text(const std::array<DriveSafeState, 3>& safe) {
  std::string yes, no;
  int n_yes = 0, n_no = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string n = std::to_string(i + 1);
    if (safe[i].confirmed) {
      yes += (yes.empty() ? "" : ", ") + n;
      ++n_yes;
    } else {
      ++n_no;
      const bool none = safe[i].last_state == hal::cia402::State::kUnknown;
      no += (no.empty() ? "" : ", ") + n + (none ? " (no statusword)" : std::string(" (last statusword: ") +
                                                                          hal::cia402::name(safe[i].last_state) + ")");
    }
  }
  std::string s;
  if (n_yes > 0) s = std::string(n_yes > 1 ? "confirmed by drives " : "confirmed by drive ") + yes;
  if (n_no > 0) s += (s.empty() ? "" : "; ") + std::string(n_no > 1 ? "NOT confirmed by drives " : "NOT confirmed by drive ") + no;
  return s;
}

std::string startup_text(const fw::StartupError& e) {
  char b[160];
  std::snprintf(b, sizeof b, "node %u: %s: %s", e.node, fw::step_name(e.step), fw::step_error_name(e.error));
  std::string s = b;
  if (e.error == fw::StepError::kSdoAbort || e.error == fw::StepError::kSdoTimeout) {
    std::snprintf(b, sizeof b, " (abort code 0x%08X)", e.abort_code);
    s += b;
  }
  if (e.error == fw::StepError::kMismatch) {
    std::snprintf(b, sizeof b, " (0x%04X:%02X wrote %u, read %u)", e.index, e.sub, e.value, e.readback);
    s += b;
  }
  return s;
}

}  // namespace flexarm::ctl
