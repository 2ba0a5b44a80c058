// The controller loop shared by flexarm-ctl and flexarm-sim --transport canopen
// (see include/flexarm/ctl/ctl_loop.hpp).
#include "flexarm/ctl/ctl_loop.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>

#include "flexarm/fw/lockstep_runner.hpp"
#include "flexarm/fw/params_convert.hpp"
#include "flexarm/fw/raw_units.hpp"
#include "flexarm/fw/scalar.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/sim/fold_planner.hpp"
#include "flexarm/sim/metrics.hpp"

namespace flexarm::ctl {
namespace {

template <class S>
LoopResult run_controller_as(hal::CanPort& port, Platform& platform, const sim::SimConfig& cfg, const LoopConfig& lc,
                             SampleObserver* observer);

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

template <class S> fw::CycleConfig<S> cycle_config(const sim::SimConfig& cfg, bool lockstep) {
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
                          SampleObserver* observer) {
  // scenario.fold_planner: plan the folds on the controller's own model before the motion
  // (sim/fold_planner.hpp); any other scenario passes unchanged.
  const sim::SimConfig cfg = sim::with_fold_plan(cfg_in);
  switch (cfg.scalar) {
    case sim::ScalarKind::kFloat: return run_controller_as<float>(port_in, platform, cfg, lc, observer);
    case sim::ScalarKind::kFixed: return run_controller_as<fw::FixedPoint>(port_in, platform, cfg, lc, observer);
    case sim::ScalarKind::kDouble: break;
  }
  return run_controller_as<double>(port_in, platform, cfg, lc, observer);
}

namespace {

/// The run's stop test and bounds for the firmware loop, from the configuration.
fw::LockstepRunConfig run_config(const sim::SimConfig& cfg, const LoopConfig& lc) {
  fw::LockstepRunConfig rc;
  rc.lockstep = lc.lockstep;
  rc.plant_timeout_ns = lc.plant_timeout_ns;
  rc.scenario_duration_s = cfg.scenario.duration_s;
  rc.hold_s = cfg.hold_s;
  rc.scenario_duration_ns = static_cast<std::uint64_t>(std::llround(cfg.scenario.duration_s * 1e9));
  rc.hold_ns = static_cast<std::uint64_t>(std::llround(cfg.hold_s * 1e9));
  rc.startup = startup_params(cfg);
  rc.startup.heartbeat_consumer_ms = lc.deadlines.heartbeat_consumer_ms;
  rc.startup.rpdo_deadline_ms = lc.deadlines.rpdo_deadline_ms;
  return rc;
}

template <class S>
LoopResult run_controller_as(hal::CanPort& port, Platform& platform, const sim::SimConfig& cfg, const LoopConfig& lc,
                             SampleObserver* observer) {
  LoopResult res;
  fw::CycleConfig<S> cc = cycle_config<S>(cfg, lc.lockstep);
  cc.feedback_deadline_ns = lc.deadlines.feedback_deadline_ns;
  auto runner = std::make_unique<fw::LockstepRunner<S>>(port, cc, run_config(cfg, lc));
  auto& cycle = runner->cycle();
  auto& master = cycle.master();
  if (lc.deadlines.heartbeat_consumer_ms != hal::canopen::kHeartbeatConsumer_ms) {
    master.set_heartbeat_timeout_ns(std::uint64_t{lc.deadlines.heartbeat_consumer_ms} * hal::canopen::kNsPerMs);
  }
  const std::uint64_t wall0 = platform.wall_ns();
  if (!runner->start(platform)) {
    const fw::LockstepRunResult r = runner->stop();
    res.interrupted = r.interrupted;
    res.startup_error = r.startup_error;
    return res;
  }
  res.started = true;

  sim::RunRecorder rec(cfg, lc.plant_name, lc.transport_name);
  const auto on_cycle = [&](const fw::CycleReport<S>& rep) {
    const fw::CycleTiming& tm = runner->last_timing();
    if (tm.counted) {
      res.syscalls_per_cycle.add(tm.kernel_calls);
      if (tm.has_compute) res.compute_ns.add(tm.compute_ns);
    }
    if (!rep.law_ran) return;
    const auto& st = cycle.controller();
    if (cycle.run_cycles() == 1) rec.begin(st);
    // The drives apply the previous cycle's command during this period.
    const sim::Joint3 applied = rec.last_commanded();
    // The recorded time, in double from the cycle's clock: rep.t_s for S = double; a
    // float run records the same times as a double run, not its float t_s.
    const double t_s = fw::time_s<double>(rep.t_start_ns - cycle.run_t0_ns());
    const sim::Sample& x = rec.record(t_s, rep.meas, rep.out, st, applied);
    if (observer != nullptr) observer->sample(x);
  };
  while (runner->step(platform, on_cycle)) {
  }
  const fw::LockstepRunResult r = runner->stop();  // NMT enter pre-operational

  for (std::size_t i = 0; i < 3; ++i) res.rx_rejected += master.drive(i).stats().rejected();
  res.rx_rejected += master.gauge().stats().rejected();
  res.rx_unknown = master.unknown().accepted + master.unknown().rejected();
  if (r.faulted) {
    rec.set_fault(fault_text(r.fault, lc.ifname), static_cast<double>(r.fault.t_ns - cycle.run_t0_ns()) * 1e-9);
  }
  res.run = rec.finish(cycle.controller(), static_cast<double>(platform.wall_ns() - wall0) * 1e-9);
  res.latency_ns = runner->latency();
  res.cycles = r.cycles;
  res.run_cycles = r.run_cycles;
  res.overruns = r.overruns;
  res.skipped_slots = r.skipped_slots;
  res.incomplete_cycles = r.incomplete_cycles;
  res.safe_cycles = r.safe_cycles;
  res.faulted = r.faulted;
  res.fault = r.fault;
  if (res.faulted) {
    std::array<hal::JointDriveState, 3> ds{};
    for (std::size_t i = 0; i < 3; ++i) ds[i] = master.drive(i).evaluate(runner->clock().now_ns());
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
  std::string yes;
  std::string no;
  int n_yes = 0;
  int n_no = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string n = std::to_string(i + 1);
    if (safe[i].confirmed) {
      yes += (yes.empty() ? "" : ", ") + n;
      ++n_yes;
    } else {
      ++n_no;
      const bool none = safe[i].last_state == hal::cia402::State::kUnknown;
      no += (no.empty() ? "" : ", ") + n +
            (none ? " (no statusword)"
                  : std::string(" (last statusword: ") + hal::cia402::name(safe[i].last_state) + ")");
    }
  }
  std::string s;
  if (n_yes > 0) s = std::string(n_yes > 1 ? "confirmed by drives " : "confirmed by drive ") + yes;
  if (n_no > 0)
    s += (s.empty() ? "" : "; ") + std::string(n_no > 1 ? "NOT confirmed by drives " : "NOT confirmed by drive ") + no;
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
