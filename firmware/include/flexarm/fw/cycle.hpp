// The firmware's 1 kHz cycle (ros2_control style read -> update -> write), heap-free,
// OS-free, never sleeping. It talks to the bus only through hal::CanPort and reads time
// only through hal::Clock; the platform (flexarm-ctl, an in-process simulation, the
// target board) decides how to wait. One cycle k, started at t_k on the period grid:
//
//   begin(t_k)   read:   SYNC (+ master heartbeat when due), one batch
//   poll()       read:   drain the port; true once every drive's feedback TPDO1 and the
//                        gauge's TPDO1 sampled at this SYNC arrived
//                        (the platform waits between polls, at most until
//                        collect_deadline_ns() = t_k + collect_window_ns)
//   finish()     update: faults, base-state estimate, fw::control_step
//                write:  the three torque RPDO1 (+ due controlword RPDO2) in ONE batch,
//                        right after computing: applied by the drives at SYNC k+1
//                        (actuation latency = one period)
//                        overrun check; next_start_ns() is the next slot on the grid
//
// Phases: kIdle -> enable() -> kEnabling (SYNC, zero torque, CiA 402 walk to operation
// enabled) -> kRunning (control law) -> request_stop() -> kStopping (zero torque,
// disable voltage) -> kStopped. Any fault -> kSafe: zero torque and quick stop on all
// drives, latched, with a CycleFault naming the cause and the node.
#pragma once

#include <array>
#include <cstdint>

#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/estimator.hpp"
#include "flexarm/fw/model.hpp"
#include "flexarm/fw/params.hpp"
#include "flexarm/fw/raw_units.hpp"
#include "flexarm/fw/startup.hpp"
#include "flexarm/hal/can.hpp"
#include "flexarm/hal/canopen_master.hpp"
#include "flexarm/hal/clock.hpp"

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

/// Why the cycle went to the safe state.
enum class FaultCause : std::uint8_t {
  kNone = 0,
  kHeartbeatLost,      ///< no heartbeat for > 0x1016 consumer time (250 ms)
  kNodeNotOperational, ///< heartbeat says the node left NMT operational
  kEmcy,               ///< drive sent an EMCY with a nonzero error code
  kDriveFault,         ///< CiA 402 fault / fault reaction active
  kDriveNotEnabled,    ///< drive left operation enabled while running
  kPdoMissing,         ///< drive feedback TPDO1 older than the deadline (3 ms)
  kGaugeStale,         ///< gauge TPDO1 older than the deadline (3 ms)
  kControlLaw,         ///< fw::control_step reported a Fault (torque/speed limit, ...)
  kBusOff,             ///< CanPort::bus_state() bus-off
  kBusErrorPassive,    ///< CanPort::bus_state() error passive
  kInterfaceDown,      ///< CanPort::bus_state() interface down
  kEnableTimeout,      ///< drive did not reach operation enabled in time
  kSendFailed,         ///< the port refused cycle frames (SYNC / commands)
  kPlantNotAnswering,  ///< lock-step: a cycle ended (platform's wall bound) with no frame from any node
  kStopRequested,      ///< platform: SIGINT / SIGTERM
  kEstimator,          ///< estimator could not be initialised (bad parameters)
  kForeignMaster,      ///< a SYNC or NMT frame from another master on the bus
  kFramesLost,         ///< the port's receive queue overflowed (rx_overflow)
  kDuplicateNode,      ///< lock-step: two TPDO1 of one node for one SYNC (node id twice)
  kGaugeSensorFault,   ///< the gauge sent its sensor-fault value (no valid reading) or an EMCY
};

constexpr const char* fault_cause_message(FaultCause c) {
  switch (c) {
    case FaultCause::kNone: return "none";
    case FaultCause::kHeartbeatLost: return "heartbeat lost";
    case FaultCause::kNodeNotOperational: return "node left NMT operational";
    case FaultCause::kEmcy: return "emergency message (EMCY)";
    case FaultCause::kDriveFault: return "CiA 402 fault";
    case FaultCause::kDriveNotEnabled: return "drive left operation enabled";
    case FaultCause::kPdoMissing: return "feedback PDO missing past its deadline";
    case FaultCause::kGaugeStale: return "strain gauge data stale";
    case FaultCause::kControlLaw: return "control law fault";
    case FaultCause::kBusOff: return "CAN bus-off";
    case FaultCause::kBusErrorPassive: return "CAN error passive";
    case FaultCause::kInterfaceDown: return "CAN interface down";
    case FaultCause::kEnableTimeout: return "CiA 402 enable timed out";
    case FaultCause::kSendFailed: return "CAN send refused";
    case FaultCause::kPlantNotAnswering: return "plant not answering";
    case FaultCause::kStopRequested: return "stop requested (signal)";
    case FaultCause::kEstimator: return "estimator parameters unusable";
    case FaultCause::kForeignMaster: return "SYNC or NMT from another master on the bus";
    case FaultCause::kFramesLost: return "received frames lost (receive queue overflow)";
    case FaultCause::kDuplicateNode: return "two feedback PDOs for one SYNC (node id used twice)";
    case FaultCause::kGaugeSensorFault: return "strain gauge sensor fault (no valid reading)";
  }
  return "unknown";
}

struct CycleFault {
  FaultCause cause = FaultCause::kNone;
  std::uint8_t node = 0;           ///< CANopen node id (0: not node-specific)
  Fault law = Fault::kNone;        ///< kControlLaw: which
  std::uint16_t emcy_code = 0;     ///< kEmcy: error code
  std::uint64_t t_ns = 0;          ///< detection time (clock)
  std::uint64_t cycle = 0;         ///< detection cycle
};

template <class S>
struct CycleConfig {
  ArmParams<S> arm{};
  ControlParams<S> control = robust_profile<S>();
  ScenarioParams<S> scenario{};
  EstimatorParams<S> estimator{};
  /// 0x1006, the one period of the cycle: the slot grid, the SYNC producer and the
  /// estimator's sample period (estimator_params) all follow it.
  std::uint64_t period_ns = hal::canopen::kCyclePeriod_ns;
  std::uint64_t collect_window_ns = 700'000;     ///< wait for feedback at most this after SYNC
  std::uint64_t feedback_deadline_ns = hal::canopen::kFeedbackDeadline_ns;  ///< 3 ms
  std::uint64_t enable_timeout_ns = 2'000'000'000;
  std::uint64_t disable_timeout_ns = 500'000'000;
  bool fault_on_error_passive = true;
  /// Lock-step (docs/hil.md "Lock-step"): time is simulated and every SYNC is answered by
  /// exactly one TPDO1 of each of the four nodes in the same cycle. A cycle that ends
  /// without all four is a fault at once (no frame from any node: kPlantNotAnswering,
  /// else kPdoMissing / kGaugeStale naming the first silent node), and a second TPDO1 of
  /// a node in one cycle is kDuplicateNode.
  bool lockstep = false;
};

/// The estimator's parameters with the cycle's period (CycleConfig::period_ns, the one
/// source): cfg.estimator.period_s is replaced.
template <class S>
EstimatorParams<S> estimator_params(const CycleConfig<S>& cfg) {
  using R = typename EstimatorParams<S>::R;
  EstimatorParams<S> p = cfg.estimator;
  p.period_s = R(static_cast<double>(cfg.period_ns) / 1e9);
  return p;
}

/// The safe phase after a fault (both modes): zero torque and quick stop go out in the
/// fault cycle's command batch and in every cycle after it; the phase is complete after
/// kSafeMinCycles cycles once the drives report they left operation enabled, or once a
/// cycle got no frame from any node or the bus is gone (nothing can confirm), and after
/// kSafeMaxCycles cycles in any case. docs/hil.md "Faults".
inline constexpr std::uint64_t kSafeMinCycles = 10;
inline constexpr std::uint64_t kSafeMaxCycles = 50;

template <class S>
struct CycleReport {
  std::uint64_t cycle = 0;
  CyclePhase phase = CyclePhase::kIdle;
  std::uint64_t t_start_ns = 0;     ///< slot on the grid (SYNC time)
  std::uint64_t finish_ns = 0;      ///< clock at finish (after the command batch)
  std::uint8_t arrived_mask = 0;    ///< bit i: node i+1's TPDO1 of this SYNC arrived
  bool all_arrived = false;
  bool sync_sent = false;
  bool law_ran = false;
  std::uint64_t node_frames = 0;    ///< frames from the nodes received in this cycle
  bool overrun = false;
  std::size_t commands_sent = 0;    ///< frames the port accepted in the command batch
  Time_s<S> t_s = Time_s<S>(0);     ///< control-law time
  Measurement<S> meas{};            ///< what the law got (the observers' estimates)
  Vec3<Angle_rad<S>> q_meas_rad = Vec3<Angle_rad<S>>::Zero();    ///< joint positions as received
  Vec3<Rate_rad_s<S>> qd_meas_rad_s = Vec3<Rate_rad_s<S>>::Zero();  ///< joint velocities as received
  Deflection_m<S> gauge_m = Deflection_m<S>(0);  ///< raw gauge deflection
  ControlOutput<S> out{};
};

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

template <class S, class Observer = NoCycleObserver>
class Cycle {
 public:
  static constexpr std::uint8_t kAllArrived = 0x0F;

  Cycle(hal::CanPort& port, const hal::Clock& clock, const CycleConfig<S>& cfg)
      : Cycle(port, clock, cfg, make_estimators(cfg.arm, estimator_params(cfg))) {}
  /// With the observers designed elsewhere, e.g. at compile time (a constexpr
  /// make_estimators), so that constructing the cycle runs no floating point for a
  /// fixed-point family (the constructor above runs the same design at run time). The
  /// design must be for cfg.period_ns (a board's compile-time design uses the default
  /// period, hal::canopen::kCyclePeriod_us, as CycleConfig does).
  Cycle(hal::CanPort& port, const hal::Clock& clock, const CycleConfig<S>& cfg, const Estimators<S>& estimators)
      : port_(port), clock_(clock), cfg_(cfg), master_(port, clock, cfg.period_ns), estimator_(estimators.base),
        joints_(estimators.joints), estimator_ok_(estimators.ok) {}

  [[nodiscard]] hal::canopen::Master& master() { return master_; }
  [[nodiscard]] const CycleConfig<S>& config() const { return cfg_; }
  [[nodiscard]] Observer& observer() { return obs_; }

  /// Start the CiA 402 walk to operation enabled (after Startup: NMT start sent).
  void enable() {
    if (phase_ != CyclePhase::kIdle) return;
    phase_ = CyclePhase::kEnabling;
    phase_t0_set_ = false;
    for (std::size_t i = 0; i < 3; ++i) master_.drive(i).enable();
    base_ = counts();
    if (!estimator_ok_) enter_safe(FaultCause::kEstimator, 0, clock_.now_ns());
  }
  /// Zero torque, then disable voltage; ends in kStopped.
  void request_stop() {
    if (phase_ == CyclePhase::kSafe || phase_ == CyclePhase::kStopped || phase_ == CyclePhase::kStopping) return;
    phase_ = CyclePhase::kStopping;
    phase_t0_set_ = false;
    for (std::size_t i = 0; i < 3; ++i) {
      master_.drive(i).set_target_torque(0);
      master_.drive(i).disable();
    }
  }
  /// A fault detected by the platform (signal, plant not answering): safe state now.
  void external_fault(FaultCause c, std::uint8_t node = 0) { enter_safe(c, node, clock_.now_ns()); }

  // ---------------------------------------------------------------- one cycle
  /// Read phase start: SYNC at t_start_ns (a slot of the period grid).
  void begin(std::uint64_t t_start_ns) {
    obs_.section(CycleSection::kTransmit);
    rep_ = CycleReport<S>{};
    rep_.cycle = cycles_;
    rep_.t_start_ns = t_start_ns;
    t_start_ns_ = t_start_ns;
    const std::size_t n = master_.send_sync(t_start_ns);
    rep_.sync_sent = master_.sync_sent() && n == master_.last_batch_size();
    sync_ok_ = rep_.sync_sent;
    polled_ = false;
    obs_.section(CycleSection::kMonitor);
    cycle_start_ = cycle_counts();
  }
  /// Drains the port and checks for faults; true when the wait is over: all four
  /// synchronous PDOs of this SYNC are in, or a fault was detected in this cycle (a fault
  /// ends the wait at once: its quick stop goes out in this cycle's batch).
  bool poll() {
    obs_.section(CycleSection::kReceive);
    const std::size_t got = master_.receive();
    obs_.section(CycleSection::kMonitor);
    const PollInputs in = poll_inputs();
    // Nothing received since this cycle's last check, at the same time, with the same
    // phase and port state: every check would give the same answer (they are functions
    // of these inputs), so skip them. A poll that returned true ended the wait, so the
    // answer of a repeated one is all_arrived (a fault found earlier is not new).
    if (got == 0 && polled_ && in == last_poll_) return rep_.all_arrived;
    rep_.arrived_mask = arrived_mask();
    rep_.all_arrived = rep_.arrived_mask == kAllArrived;
    rep_.node_frames = master_.node_frames() - cycle_start_.node_frames;
    const bool was_safe = phase_ == CyclePhase::kSafe;
    check_faults(in);
    polled_ = true;
    last_poll_ = in;  // the checks read the port, they do not change it
    last_poll_.phase = phase_;
    return rep_.all_arrived || (!was_safe && phase_ == CyclePhase::kSafe);
  }
  [[nodiscard]] std::uint64_t collect_deadline_ns() const { return t_start_ns_ + cfg_.collect_window_ns; }

  /// Update + write. Returns this cycle's report.
  const CycleReport<S>& finish() {
    poll();
    const std::uint64_t now = clock_.now_ns();
    if (cfg_.lockstep && !rep_.all_arrived && active()) lockstep_incomplete(now);
    switch (phase_) {
      case CyclePhase::kEnabling: enabling(now); break;
      case CyclePhase::kRunning: running(now); break;
      case CyclePhase::kStopping: stopping(now); break;
      default: break;
    }
    obs_.section(CycleSection::kTransmit);
    if (phase_ != CyclePhase::kRunning) {
      for (std::size_t i = 0; i < 3; ++i) master_.drive(i).set_target_torque(0);
    }
    if (phase_ != CyclePhase::kIdle && phase_ != CyclePhase::kStopped) {
      rep_.commands_sent = master_.send_commands(now);
      // A refused command frame is a lost command (lock-step: a different result).
      if (rep_.commands_sent != master_.last_batch_size() && phase_ != CyclePhase::kSafe) {
        enter_safe(FaultCause::kSendFailed, 0, now);
        rep_.commands_sent = master_.send_commands(now);
      }
    }
    obs_.section(CycleSection::kMonitor);
    if (phase_ == CyclePhase::kSafe) {
      ++safe_cycles_;
      if (rep_.node_frames == 0) safe_silent_ = true;
    }
    const std::uint64_t end = clock_.now_ns();
    rep_.finish_ns = end;
    rep_.phase = phase_;
    // Overrun: the cycle's work ended after its slot; the next cycle starts on the grid.
    next_start_ns_ = t_start_ns_ + cfg_.period_ns;
    if (end > next_start_ns_) {
      const std::uint64_t slots = (end - t_start_ns_) / cfg_.period_ns;  // >= 1
      ++overruns_;
      skipped_slots_ += slots;  // slots whose start time had passed
      next_start_ns_ = t_start_ns_ + (slots + 1) * cfg_.period_ns;
      rep_.overrun = true;
    }
    if (!rep_.all_arrived) ++incomplete_cycles_;
    ++cycles_;
    obs_.section(CycleSection::kEnd);
    return rep_;
  }

  /// One whole cycle: begin, then poll/wait until all arrived or the collect deadline,
  /// then finish. wait(deadline_ns) blocks in the platform (or lets a simulated plant
  /// run) and returns false to stop waiting (lock-step wall-clock timeout).
  template <class Wait>
  const CycleReport<S>& run_once(std::uint64_t t_start_ns, Wait&& wait) {
    begin(t_start_ns);
    while (!poll()) {
      if (clock_.now_ns() >= collect_deadline_ns()) break;
      if (!wait(collect_deadline_ns())) break;
    }
    return finish();
  }

  // ---------------------------------------------------------------- status
  [[nodiscard]] CyclePhase phase() const { return phase_; }
  [[nodiscard]] const CycleFault& fault() const { return fault_; }
  [[nodiscard]] bool faulted() const { return fault_.cause != FaultCause::kNone; }
  [[nodiscard]] std::uint64_t next_start_ns() const { return next_start_ns_; }
  [[nodiscard]] std::uint64_t cycles() const { return cycles_; }
  [[nodiscard]] std::uint64_t overruns() const { return overruns_; }
  [[nodiscard]] std::uint64_t skipped_slots() const { return skipped_slots_; }
  [[nodiscard]] std::uint64_t incomplete_cycles() const { return incomplete_cycles_; }
  [[nodiscard]] std::uint64_t run_cycles() const { return run_cycles_; }
  /// Cycles ended in the safe phase (the fault cycle included).
  [[nodiscard]] std::uint64_t safe_cycles() const { return safe_cycles_; }
  /// The safe phase is complete (see kSafeMinCycles): the platform stops cycling.
  [[nodiscard]] bool safe_complete() const {
    if (phase_ != CyclePhase::kSafe) return false;
    if (safe_cycles_ >= kSafeMaxCycles) return true;
    if (safe_cycles_ < kSafeMinCycles) return false;
    const auto c = fault_.cause;
    const bool bus_gone = c == FaultCause::kInterfaceDown || c == FaultCause::kBusOff || c == FaultCause::kSendFailed;
    return drives_safe() || safe_silent_ || bus_gone;
  }
  [[nodiscard]] const ControllerState<S>& controller() const { return st_; }
  [[nodiscard]] const BaseEstimator<S>& estimator() const { return estimator_; }
  [[nodiscard]] const JointObserver<S>& joint_observer() const { return joints_; }
  [[nodiscard]] const BaseEstimate<S>& estimate() const { return est_; }
  [[nodiscard]] const CycleReport<S>& report() const { return rep_; }
  /// Drives have reached the safe state (quick stop active / switch on disabled / fault).
  [[nodiscard]] bool drives_safe() const {
    for (std::size_t i = 0; i < 3; ++i) {
      const auto s = master_.drive(i).evaluate(clock_.now_ns()).state;
      if (s == hal::cia402::State::kOperationEnabled) return false;
    }
    return true;
  }
  /// Time the run (kRunning) started on the grid.
  [[nodiscard]] std::uint64_t run_t0_ns() const { return run_t0_ns_; }

 private:
  [[nodiscard]] std::uint8_t arrived_mask() {
    const std::uint64_t sync_t = t_start_ns_;
    std::uint8_t mask = 0;
    if (!sync_ok_) return 0;
    for (std::size_t i = 0; i < 3; ++i) {
      const auto s = master_.drive(i).evaluate(sync_t);
      if (s.has_feedback && s.feedback_t_ns >= sync_t) mask = static_cast<std::uint8_t>(mask | (1u << i));
    }
    const auto g = master_.gauge().evaluate(sync_t);
    if (g.has_sample && g.t_ns >= sync_t) mask = static_cast<std::uint8_t>(mask | 0x08u);
    return mask;
  }

  /// What the monitors compare with: counters of the master and the port.
  struct Counts {
    std::array<std::uint64_t, 4> boot_ups{};
    std::array<std::uint64_t, 4> heartbeats{};
    std::array<std::uint64_t, 4> feedback{};
    std::uint64_t node_frames = 0;
    std::uint64_t foreign = 0;
    std::uint64_t foreign_nmt = 0;
    std::uint64_t rx_overflow = 0;
    std::uint64_t link_down = 0;
  };
  [[nodiscard]] Counts counts() const {
    Counts c = node_counts();
    const auto pc = port_.counters();
    c.rx_overflow = pc.rx_overflow;
    c.link_down = pc.link_down_events;
    return c;
  }
  /// counts() without the port's counters.
  [[nodiscard]] Counts node_counts() const {
    Counts c{};
    for (std::size_t i = 0; i < 4; ++i) {
      const auto& hb = i < 3 ? master_.drive(i).heartbeat() : master_.gauge().heartbeat();
      c.boot_ups[i] = hb.boot_ups;
      c.heartbeats[i] = hb.count;
      c.feedback[i] = i < 3 ? master_.drive(i).feedback_count() : master_.gauge().sample_count();
    }
    c.node_frames = master_.node_frames();
    c.foreign = master_.foreign_syncs() + master_.foreign_nmt();
    c.foreign_nmt = master_.foreign_nmt();
    return c;
  }
  /// The counters a cycle compares with their values at begin().
  struct CycleCounts {
    std::array<std::uint64_t, 4> feedback{};
    std::uint64_t node_frames = 0;
  };
  [[nodiscard]] CycleCounts cycle_counts() const {
    CycleCounts c;
    for (std::size_t i = 0; i < 3; ++i) c.feedback[i] = master_.drive(i).feedback_count();
    c.feedback[3] = master_.gauge().sample_count();
    c.node_frames = master_.node_frames();
    return c;
  }
  /// What poll()'s checks depend on besides the received frames.
  struct PollInputs {
    std::uint64_t now_ns = 0;
    CyclePhase phase = CyclePhase::kIdle;
    hal::CanBusState bus = hal::CanBusState::kErrorActive;
    std::uint64_t rx_overflow = 0;
    std::uint64_t link_down = 0;
    friend bool operator==(const PollInputs&, const PollInputs&) = default;
  };
  /// The port is read only in the phases whose checks read it, bus state first (the
  /// order check_faults always had: a port's bus_state() may update its counters).
  [[nodiscard]] PollInputs poll_inputs() const {
    PollInputs in{clock_.now_ns(), phase_};
    if (checks_run()) {
      in.bus = port_.bus_state();
      const auto pc = port_.counters();
      in.rx_overflow = pc.rx_overflow;
      in.link_down = pc.link_down_events;
    }
    return in;
  }
  /// check_faults does something in this phase.
  [[nodiscard]] bool checks_run() const {
    return phase_ != CyclePhase::kIdle && phase_ != CyclePhase::kStopped && phase_ != CyclePhase::kSafe;
  }

  [[nodiscard]] bool active() const {
    return phase_ == CyclePhase::kEnabling || phase_ == CyclePhase::kRunning || phase_ == CyclePhase::kStopping;
  }

  /// Lock-step: the cycle ended (the platform's wall-clock bound) without all four TPDO1.
  void lockstep_incomplete(std::uint64_t now) {
    if (!sync_ok_) return;  // check_faults reports the refused SYNC
    if (rep_.node_frames == 0) return enter_safe(FaultCause::kPlantNotAnswering, 0, now);
    for (std::size_t i = 0; i < 3; ++i) {
      if ((rep_.arrived_mask & (1u << i)) == 0) {
        return enter_safe(FaultCause::kPdoMissing, static_cast<std::uint8_t>(i + 1), now);
      }
    }
    enter_safe(FaultCause::kGaugeStale, hal::canopen::kGaugeNodeId, now);
  }

  void enter_safe(FaultCause c, std::uint8_t node, std::uint64_t now, Fault law = Fault::kNone,
                  std::uint16_t code = 0) {
    if (fault_.cause == FaultCause::kNone) fault_ = {c, node, law, code, now, cycles_};
    phase_ = CyclePhase::kSafe;
    for (std::size_t i = 0; i < 3; ++i) {
      master_.drive(i).set_target_torque(0);
      master_.drive(i).quick_stop();
    }
  }

  /// in: poll_inputs() of this poll (time, bus state, port counters).
  void check_faults(const PollInputs& in) {
    if (!checks_run()) return;
    const std::uint64_t now = in.now_ns;
    const hal::CanBusState bs = in.bus;
    if (bs == hal::CanBusState::kInterfaceDown) return enter_safe(FaultCause::kInterfaceDown, 0, now);
    if (bs == hal::CanBusState::kBusOff) return enter_safe(FaultCause::kBusOff, 0, now);
    if (bs == hal::CanBusState::kErrorPassive && cfg_.fault_on_error_passive) {
      return enter_safe(FaultCause::kBusErrorPassive, 0, now);
    }
    if (!sync_ok_) return enter_safe(FaultCause::kSendFailed, 0, now);
    // The counters are read where they are (no Counts copy: node_counts() zeroed and
    // filled 112 bytes per check, docs/cross.md).
    if (in.link_down != base_.link_down) return enter_safe(FaultCause::kInterfaceDown, 0, now);
    if (in.rx_overflow != base_.rx_overflow) return enter_safe(FaultCause::kFramesLost, 0, now);
    if (master_.foreign_syncs() + master_.foreign_nmt() != base_.foreign) {
      // An NMT command names the node it addressed (e.g. a reset of drive 1).
      const bool nmt = master_.foreign_nmt() != base_.foreign_nmt;
      return enter_safe(FaultCause::kForeignMaster, nmt ? master_.foreign_nmt_node() : 0, now);
    }
    const bool stopping = phase_ == CyclePhase::kStopping;
    for (std::size_t i = 0; i < 4; ++i) {
      const auto node = static_cast<std::uint8_t>(i + 1);
      const auto& hb = i < 3 ? master_.drive(i).heartbeat() : master_.gauge().heartbeat();
      if (hb.lost(now)) return enter_safe(FaultCause::kHeartbeatLost, node, now);
      // After NMT start (enable()): a boot-up is a reset; a heartbeat that does not say
      // operational, after one that did, means the node was stopped or sent to
      // pre-operational (one sent before the node processed NMT start may still arrive).
      if (hb.count != base_.heartbeats[i] && hb.state == hal::canopen::NmtState::kOperational) {
        op_seen_[i] = true;
      }
      const bool reset = hb.boot_ups != base_.boot_ups[i];
      const bool left = op_seen_[i] && hb.state != hal::canopen::NmtState::kOperational;
      if (reset || left) return enter_safe(FaultCause::kNodeNotOperational, node, now);
      const std::uint64_t feedback = i < 3 ? master_.drive(i).feedback_count() : master_.gauge().sample_count();
      if (cfg_.lockstep && feedback - cycle_start_.feedback[i] > 1) {
        return enter_safe(FaultCause::kDuplicateNode, node, now);
      }
    }
    for (std::size_t i = 0; i < 3; ++i) {
      const auto node = static_cast<std::uint8_t>(i + 1);
      auto& d = master_.drive(i);
      if (d.emcy_count() != emcy_seen_[i]) {
        emcy_seen_[i] = d.emcy_count();
        if (d.last_emcy().error_code != hal::canopen::emcy_code::kNoError && !stopping) {
          return enter_safe(FaultCause::kEmcy, node, now, Fault::kNone, d.last_emcy().error_code);
        }
      }
      const auto s = d.evaluate(now);
      if (s.state == hal::cia402::State::kFault || s.state == hal::cia402::State::kFaultReactionActive) {
        return enter_safe(FaultCause::kDriveFault, node, now);
      }
      if (phase_ == CyclePhase::kRunning) {
        if (s.state != hal::cia402::State::kOperationEnabled) return enter_safe(FaultCause::kDriveNotEnabled, node, now);
        if (!s.has_feedback || hal::age_ns(s.feedback_t_ns, now) > cfg_.feedback_deadline_ns) {
          return enter_safe(FaultCause::kPdoMissing, node, now);
        }
      }
    }
    {
      // The gauge's own report that it has no valid reading: the 0x2100 sensor-fault value
      // or an EMCY (0x7300 sensor); never replaced by a plausible deflection.
      const auto& gauge = master_.gauge();
      const bool emcy = gauge.emcy_count() != gauge_emcy_seen_;
      const bool invalid = gauge.sensor_faults() != gauge_faults_seen_;
      gauge_emcy_seen_ = gauge.emcy_count();
      gauge_faults_seen_ = gauge.sensor_faults();
      if (invalid ||
          (emcy && gauge.last_emcy().error_code != hal::canopen::emcy_code::kNoError)) {
        return enter_safe(FaultCause::kGaugeSensorFault, hal::canopen::kGaugeNodeId, now, Fault::kNone,
                          emcy ? gauge.last_emcy().error_code : 0);
      }
    }
    if (phase_ == CyclePhase::kRunning) {
      const auto g = master_.gauge().evaluate(now);
      if (!g.has_sample || hal::age_ns(g.t_ns, now) > cfg_.feedback_deadline_ns) {
        return enter_safe(FaultCause::kGaugeStale, hal::canopen::kGaugeNodeId, now);
      }
    }
  }

  void enabling(std::uint64_t now) {
    if (!phase_t0_set_) {
      phase_t0_ns_ = t_start_ns_;
      phase_t0_set_ = true;
    }
    bool all = true;
    std::uint8_t first_missing = 0;
    for (std::size_t i = 0; i < 3 && all; ++i) {
      if (!master_.drive(i).evaluate(now).usable) {
        all = false;
        first_missing = static_cast<std::uint8_t>(i + 1);
      }
    }
    if (all && !master_.gauge().evaluate(now).usable) {
      all = false;
      first_missing = hal::canopen::kGaugeNodeId;
    }
    if (all && rep_.all_arrived) {
      phase_ = CyclePhase::kRunning;
      run_t0_ns_ = t_start_ns_;
      running(now);
      return;
    }
    if (t_start_ns_ - phase_t0_ns_ > cfg_.enable_timeout_ns) enter_safe(FaultCause::kEnableTimeout, first_missing, now);
  }

  void stopping(std::uint64_t now) {
    if (!phase_t0_set_) {
      phase_t0_ns_ = t_start_ns_;
      phase_t0_set_ = true;
    }
    bool all = true;
    for (std::size_t i = 0; i < 3; ++i) {
      const auto s = master_.drive(i).evaluate(now).state;
      all = all && (s == hal::cia402::State::kSwitchOnDisabled || s == hal::cia402::State::kReadyToSwitchOn);
    }
    if (all || t_start_ns_ - phase_t0_ns_ > cfg_.disable_timeout_ns) {
      phase_ = CyclePhase::kStopped;
    }
  }

  void running(std::uint64_t now) {
    obs_.section(CycleSection::kEstimate);
    if constexpr (kIsFixed<S>) fx::clear_status();  // a saturation from here on faults this cycle
    Measurement<S> m{};
    Vec3<Angle_rad<S>> q_meas;
    Vec3<Rate_rad_s<S>> qd_meas;
    for (std::size_t i = 0; i < 3; ++i) {
      const auto s = master_.drive(i).evaluate(now);
      q_meas[static_cast<int>(i)] = position_rad<Angle_rad<S>>(s.position_counts);
      qd_meas[static_cast<int>(i)] = velocity_rad_s<Rate_rad_s<S>>(s.velocity_lsb);
    }
    // Joint state: over the interval that just ended the drives applied the torque of
    // cycle k-2, i.e. its reference acceleration qdd_prev_ (see below).
    const JointEstimate<S> je = joints_.update(rep_.arrived_mask, q_meas, qd_meas, qdd_prev_);
    m.q_rad = je.q_rad;
    m.qd_rad_s = je.qd_rad_s;
    // The speed limit is a safety check on what the drives report: a measured speed
    // beyond it reaches the law's check unfiltered (the observer would delay it).
    for (int i = 0; i < 3; ++i) {
      if (cfg_.control.joint_speed_limit_rad_s < math::abs(qd_meas[i])) m.qd_rad_s[i] = qd_meas[i];
    }
    rep_.q_meas_rad = q_meas;
    rep_.qd_meas_rad_s = qd_meas;
    const auto g = master_.gauge().evaluate(now);
    const bool have_gauge = (rep_.arrived_mask & 0x08u) != 0;
    const Deflection_m<S> y = deflection_m<Deflection_m<S>>(g.deflection_lsb);
    rep_.gauge_m = y;
    const ModelTerms<S> mt = compute_model(cfg_.arm, bodies_, m.q_rad, m.qd_rad_s);
    // Imposed force: over the interval that just ended, the drives applied the torque of
    // cycle k-2 (reference qdd_prev_); from now on they apply cycle k-1's (qdd_next_).
    const Force_N<S> w_end = imposed_force_N(mt, qdd_prev_);
    const Force_N<S> w_last =
        estimator_.started() ? Force_N<S>(Ratio_1<S>(0.5) * Force_N<S>(w_start_ + w_end)) : w_end;
    const Force_N<S> w_now = imposed_force_N(mt, qdd_next_);
    est_ = estimator_.update(have_gauge, y, w_last, w_now);
    w_start_ = w_now;
    m.base_deflection_m = est_.deflection_m;
    m.base_velocity_m_s = est_.velocity_m_s;
    m.base_accel_m_s2 = est_.accel_m_s2;

    obs_.section(CycleSection::kLaw);
    const Time_s<S> t_s = time_s<Time_s<S>>(t_start_ns_ - run_t0_ns_);
    if (run_cycles_ == 0) st_ = control_init(cfg_.arm, cfg_.scenario, m);
    const ControlOutput<S> out = control_step(cfg_.arm, cfg_.control, st_, m, t_s, mt);
    ++run_cycles_;
    rep_.law_ran = true;
    rep_.t_s = t_s;
    rep_.meas = m;
    rep_.out = out;
    obs_.section(CycleSection::kTransmit);
    qdd_prev_ = qdd_next_;
    qdd_next_ = out.qdd_ref_rad_s2;
    if (out.mode == Mode::kFault) {
      qdd_next_.setZero();
      return enter_safe(FaultCause::kControlLaw, 0, now, out.fault);
    }
    for (std::size_t i = 0; i < 3; ++i) {
      master_.drive(i).set_target_torque(torque_permille(out.tau_Nm[static_cast<int>(i)]));
    }
  }

  hal::CanPort& port_;
  const hal::Clock& clock_;
  [[no_unique_address]] Observer obs_{};
  CycleConfig<S> cfg_;
  LinkBodies<S> bodies_ = link_bodies(cfg_.arm);  ///< compute_model's parameter-only part
  hal::canopen::Master master_;
  BaseEstimator<S> estimator_{};
  JointObserver<S> joints_{};
  bool estimator_ok_ = false;
  BaseEstimate<S> est_{};
  ControllerState<S> st_{};
  Vec3<JointAccel_rad_s2<S>> qdd_prev_ = Vec3<JointAccel_rad_s2<S>>::Zero();
  Vec3<JointAccel_rad_s2<S>> qdd_next_ = Vec3<JointAccel_rad_s2<S>>::Zero();
  Force_N<S> w_start_ = Force_N<S>(0);
  CyclePhase phase_ = CyclePhase::kIdle;
  CycleFault fault_{};
  CycleReport<S> rep_{};
  Counts base_{};         ///< at enable()
  CycleCounts cycle_start_{};  ///< at begin()
  std::array<bool, 4> op_seen_{};  ///< an operational heartbeat arrived after enable()
  std::uint64_t safe_cycles_ = 0;
  bool safe_silent_ = false;
  std::array<std::uint64_t, 3> emcy_seen_{};
  std::uint64_t gauge_emcy_seen_ = 0;
  std::uint64_t gauge_faults_seen_ = 0;
  std::uint64_t t_start_ns_ = 0;
  std::uint64_t next_start_ns_ = 0;
  std::uint64_t phase_t0_ns_ = 0;
  bool phase_t0_set_ = false;
  bool sync_ok_ = false;
  bool polled_ = false;     ///< poll() checked in this cycle (last_poll_ valid)
  PollInputs last_poll_{};  ///< the inputs after that check
  std::uint64_t run_t0_ns_ = 0;
  std::uint64_t cycles_ = 0;
  std::uint64_t overruns_ = 0;
  std::uint64_t skipped_slots_ = 0;
  std::uint64_t incomplete_cycles_ = 0;
  std::uint64_t run_cycles_ = 0;
};

}  // namespace flexarm::fw
