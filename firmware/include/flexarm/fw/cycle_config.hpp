// What a platform gives the cycle (CycleConfig) and what it gets back from every cycle
// (CycleReport), the cycle's phases, and the sections a cycle observer sees (for the
// per-phase instruction counts of the boards, docs/cross.md).
#pragma once

#include <cstddef>
#include <cstdint>

#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/estimator.hpp"
#include "flexarm/fw/params.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/canopen_master.hpp"  // kFeedbackDeadline_ns

namespace flexarm::fw {

enum class CyclePhase : std::uint8_t { kIdle, kEnabling, kRunning, kStopping, kStopped, kSafe };

constexpr const char* phase_name(CyclePhase p) {
  switch (p) {
    case CyclePhase::kIdle: return "idle";
    case CyclePhase::kEnabling: return "enabling";
    case CyclePhase::kRunning: return "running";
    case CyclePhase::kStopping: return "stopping";
    case CyclePhase::kStopped: return "stopped";
    case CyclePhase::kSafe: return "safe (fault)";
  }
  return "unknown";
}

template <class S> struct CycleConfig {
  ArmParams<S> arm{};
  ControlParams<S> control = robust_profile<S>();
  ScenarioParams<S> scenario{};
  EstimatorParams<S> estimator{};
  /// 0x1006, the one period of the cycle: the slot grid, the SYNC producer and the
  /// estimator's sample period (estimator_params) all follow it.
  std::uint64_t period_ns = hal::canopen::kCyclePeriod_ns;
  std::uint64_t collect_window_ns = 700'000;  ///< wait for feedback at most this after SYNC
  std::uint64_t feedback_deadline_ns = hal::canopen::kFeedbackDeadline_ns;  ///< 3 ms
  std::uint64_t enable_timeout_ns = 2'000'000'000;
  std::uint64_t disable_timeout_ns = 500'000'000;
  bool fault_on_error_passive = true;
  /// Lock-step (docs/hil.md "Lock-step"): time is simulated and every SYNC is answered by
  /// exactly one TPDO1 of each node of the table (hal::canopen::kNodes) in the same cycle.
  /// A cycle that ends without all of them is a fault at once (no frame from any node: kPlantNotAnswering,
  /// else kPdoMissing / kGaugeStale naming the first silent node), and a second TPDO1 of
  /// a node in one cycle is kDuplicateNode.
  bool lockstep = false;
};

/// The estimator's parameters with the cycle's period (CycleConfig::period_ns, the one
/// source): cfg.estimator.period_s is replaced.
template <class S> EstimatorParams<S> estimator_params(const CycleConfig<S>& cfg) {
  using R = typename EstimatorParams<S>::R;
  EstimatorParams<S> p = cfg.estimator;
  p.period_s = R(static_cast<double>(cfg.period_ns) / 1e9);
  return p;
}

template <class S> struct CycleReport {
  std::uint64_t cycle = 0;
  CyclePhase phase = CyclePhase::kIdle;
  std::uint64_t t_start_ns = 0;   ///< slot on the grid (SYNC time)
  std::uint64_t finish_ns = 0;    ///< clock at finish (after the command batch)
  std::uint8_t arrived_mask = 0;  ///< bit kNodes[k].arrival_bit: node k's TPDO1 of this SYNC arrived
  bool all_arrived = false;
  bool sync_sent = false;
  bool law_ran = false;
  std::uint64_t node_frames = 0;  ///< frames from the nodes received in this cycle
  bool overrun = false;
  std::size_t commands_sent = 0;                                    ///< frames the port accepted in the command batch
  Time_s<S> t_s = Time_s<S>(0);                                     ///< control-law time
  Measurement<S> meas{};                                            ///< what the law got (the observers' estimates)
  Vec3<Angle_rad<S>> q_meas_rad = Vec3<Angle_rad<S>>::Zero();       ///< joint positions as received
  Vec3<Rate_rad_s<S>> qd_meas_rad_s = Vec3<Rate_rad_s<S>>::Zero();  ///< joint velocities as received
  Deflection_m<S> gauge_m = Deflection_m<S>(0);                     ///< raw gauge deflection
  ControlOutput<S> out{};
};

/// A new cycle's report, field for field as a value-initialised report except the
/// law's part (t_s, meas, q_meas_rad, qd_meas_rad_s, gauge_m, out: ~180 of its bytes),
/// which BasicCycle::running() overwrites whole whenever the law runs: zeroing all of it
/// every cycle was ~150 instructions per cycle on the Cortex-M4F (docs/cross.md "Branch
/// q9bus"). law_ran is cleared; clear_law_part() zeroes the rest when a cycle ends
/// without the law.
template <class S> void start_report(CycleReport<S>& r, std::uint64_t cycle, std::uint64_t t_start_ns) {
  r.cycle = cycle;
  r.phase = CyclePhase::kIdle;
  r.t_start_ns = t_start_ns;
  r.finish_ns = 0;
  r.arrived_mask = 0;
  r.all_arrived = false;
  r.sync_sent = false;
  r.law_ran = false;
  r.node_frames = 0;
  r.overrun = false;
  r.commands_sent = 0;
}
/// The law's part of a report as a value-initialised one has it.
template <class S> void clear_law_part(CycleReport<S>& r) {
  const CycleReport<S> zero{};
  r.t_s = zero.t_s;
  r.meas = zero.meas;
  r.q_meas_rad = zero.q_meas_rad;
  r.qd_meas_rad_s = zero.qd_meas_rad_s;
  r.gauge_m = zero.gauge_m;
  r.out = zero.out;
}

/// The parts of a cycle, for an observer that measures them (docs/cross.md "Instructions
/// per cycle and phase"): the cycle tells its observer where it is; the default observer
/// does nothing.
enum class CycleSection : std::uint8_t {
  kReceive,   ///< receive and decode: Master::receive (drain, decode into the node states)
  kMonitor,   ///< fault checks: bus state, counters, heartbeats, CiA 402 states, deadlines
  kEstimate,  ///< measurement conversion, joint-state observer, compute_model, base-state estimator
  kLaw,       ///< control_step
  kTransmit,  ///< encode and transmit: SYNC (+ heartbeat), torque and controlword RPDOs
  kEnd,       ///< the cycle's work is over (finish() returns)
};
inline constexpr std::size_t kCycleSections = 5;  ///< the measured ones (before kEnd)

constexpr const char* section_name(CycleSection s) {
  switch (s) {
    case CycleSection::kReceive: return "receive";
    case CycleSection::kMonitor: return "monitor";
    case CycleSection::kEstimate: return "estimate";
    case CycleSection::kLaw: return "law";
    case CycleSection::kTransmit: return "transmit";
    case CycleSection::kEnd: return "end";
  }
  return "unknown";
}

/// The default cycle observer: compiles to nothing. An observer is any type with
/// section(CycleSection): called when the cycle enters that section (all the work up to
/// the next call belongs to it).
struct NoCycleObserver {
  constexpr void section(CycleSection /*s*/) const {}
};

}  // namespace flexarm::fw
