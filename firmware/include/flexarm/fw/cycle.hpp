// The firmware's 1 kHz cycle (ros2_control style read -> update -> write), heap-free,
// OS-free, never sleeping. It talks to the bus only through a fw::CycleBus (cycle_bus.hpp:
// hal::canopen::Master over a hal::CanPort, or any other model) and reads time only
// through hal::Clock; the platform (flexarm-ctl, an in-process simulation, the target
// board) decides how to wait. One cycle k, started at t_k on the period grid -- the whole
// path of one cycle, frame -> HAL -> estimator -> law -> frame, is this file, top to bottom:
//
//   begin(t_k)   read:   SYNC (+ master heartbeat when due), one batch
//   poll()       read:   drain the port (Master::receive: decode into the devices); true
//                        once every node's synchronous TPDO of this SYNC arrived (the
//                        platform waits between polls, at most until
//                        collect_deadline_ns() = t_k + collect_window_ns); the fault
//                        checks (cycle_monitor.hpp)
//   finish()     update: the phase machine; running(): feedback -> joint observer ->
//                        compute_model -> base estimator (cycle_estimate.hpp) ->
//                        fw::control_step
//                write:  the torque RPDO1 of every drive (+ due controlword RPDO2) in ONE
//                        batch, right after computing: applied by the drives at SYNC k+1
//                        (actuation latency = one period)
//                        overrun check; next_start_ns() is the next slot on the grid
//
// Phases: kIdle -> enable() -> kEnabling (SYNC, zero torque, CiA 402 walk to operation
// enabled) -> kRunning (control law) -> request_stop() -> kStopping (zero torque,
// disable voltage) -> kStopped. Any fault -> kSafe: zero torque and quick stop on all
// drives, latched, with a CycleFault (cycle_fault.hpp) naming the cause and the node.
//
// fw::BasicCycle<S, Bus> works on a bus owned elsewhere; fw::Cycle<S> owns a
// hal::canopen::Master on the platform's CanPort (what flexarm-ctl, the simulator and the
// boards use).
#pragma once

#include <cstddef>
#include <cstdint>

#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/cycle_bus.hpp"
#include "flexarm/fw/cycle_config.hpp"
#include "flexarm/fw/cycle_estimate.hpp"
#include "flexarm/fw/cycle_fault.hpp"
#include "flexarm/fw/cycle_monitor.hpp"
#include "flexarm/fw/estimator.hpp"
#include "flexarm/fw/model.hpp"
#include "flexarm/fw/params.hpp"
#include "flexarm/fw/raw_units.hpp"
#include "flexarm/hal/can.hpp"
#include "flexarm/hal/canopen_master.hpp"
#include "flexarm/hal/clock.hpp"

namespace flexarm::fw {

template <class S, CycleBus Bus, class Observer = NoCycleObserver> class BasicCycle {
 public:
  static constexpr std::uint8_t kAllArrived = hal::canopen::kAllArrivedMask;

  BasicCycle(Bus& bus, const hal::Clock& clock, const CycleConfig<S>& cfg)
      : BasicCycle(bus, clock, cfg, make_estimators(cfg.arm, estimator_params(cfg))) {}
  /// With the observers designed elsewhere, e.g. at compile time (a constexpr
  /// make_estimators), so that constructing the cycle runs no floating point for a
  /// fixed-point family (the constructor above runs the same design at run time). The
  /// design must be for cfg.period_ns (a board's compile-time design uses the default
  /// period, hal::canopen::kCyclePeriod_us, as CycleConfig does).
  BasicCycle(Bus& bus, const hal::Clock& clock, const CycleConfig<S>& cfg, const Estimators<S>& estimators)
      : bus_(bus), clock_(clock), cfg_(cfg), est_(cfg.arm, estimators) {}

  [[nodiscard]] Bus& bus() { return bus_; }
  [[nodiscard]] const CycleConfig<S>& config() const { return cfg_; }
  [[nodiscard]] Observer& observer() { return obs_; }

  /// Start the CiA 402 walk to operation enabled (after Startup: NMT start sent).
  void enable() {
    if (phase_ != CyclePhase::kIdle) return;
    phase_ = CyclePhase::kEnabling;
    phase_t0_set_ = false;
    // The law's state without its first measurement (the plan): here, not in the first
    // running cycle. Fixed point: a saturation in it is the law's fault, as in a cycle.
    if constexpr (kIsFixed<S>) fx::clear_status();
    st_ = control_prepare(cfg_.scenario);
    bool plan_overflow = false;
    if constexpr (kIsFixed<S>) plan_overflow = fx::status().overflow;
    for (std::size_t i = 0; i < kDriveCount; ++i) bus_.drive(i).enable();
    monitor_.arm(bus_);
    if (!est_.ok()) enter_safe(FaultCause::kEstimator, 0, clock_.now_ns());
    if (plan_overflow) enter_safe(FaultCause::kControlLaw, 0, clock_.now_ns(), Fault::kArithmeticOverflow);
  }
  /// Zero torque, then disable voltage; ends in kStopped.
  void request_stop() {
    if (phase_ == CyclePhase::kSafe || phase_ == CyclePhase::kStopped || phase_ == CyclePhase::kStopping) return;
    phase_ = CyclePhase::kStopping;
    phase_t0_set_ = false;
    for (std::size_t i = 0; i < kDriveCount; ++i) {
      bus_.drive(i).set_target_torque(0);
      bus_.drive(i).disable();
    }
  }
  /// A fault detected by the platform (signal, plant not answering): safe state now.
  void external_fault(FaultCause c, std::uint8_t node = 0) { enter_safe(c, node, clock_.now_ns()); }

  // ---------------------------------------------------------------- one cycle
  /// Read phase start: SYNC at t_start_ns (a slot of the period grid).
  void begin(std::uint64_t t_start_ns) {
    obs_.section(CycleSection::kTransmit);
    start_report(rep_, cycles_, t_start_ns);  // the law's part: at finish(), if the law did not run
    t_start_ns_ = t_start_ns;
    const std::size_t n = bus_.send_sync(t_start_ns);
    rep_.sync_sent = bus_.sync_sent() && n == bus_.last_batch_size();
    sync_ok_ = rep_.sync_sent;
    polled_ = false;
    obs_.section(CycleSection::kMonitor);
    monitor_.begin_cycle(bus_);
  }
  /// Drains the port and checks for faults; true when the wait is over: every node's
  /// synchronous PDO of this SYNC is in, or a fault was detected in this cycle (a fault
  /// ends the wait at once: its quick stop goes out in this cycle's batch).
  bool poll() {
    obs_.section(CycleSection::kReceive);
    const std::size_t got = bus_.receive();
    obs_.section(CycleSection::kMonitor);
    const PollInputs in = poll_inputs();
    // Nothing received since this cycle's last check, at the same time, with the same
    // phase and port state: every check would give the same answer (they are functions
    // of these inputs), so skip them. A poll that returned true ended the wait, so the
    // answer of a repeated one is all_arrived (a fault found earlier is not new).
    if (got == 0 && polled_ && in == last_poll_) return rep_.all_arrived;
    // Nothing received since this cycle's last poll: what arrived is the same.
    if (got != 0 || !polled_) {
      rep_.arrived_mask = sync_ok_ ? CycleMonitor::arrived_mask(bus_, t_start_ns_) : std::uint8_t{0};
      rep_.all_arrived = rep_.arrived_mask == kAllArrived;
      rep_.node_frames = monitor_.node_frames_this_cycle(bus_);
    }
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
      case CyclePhase::kStopping: stopping(); break;
      default: break;
    }
    obs_.section(CycleSection::kTransmit);
    if (phase_ != CyclePhase::kRunning) {
      for (std::size_t i = 0; i < kDriveCount; ++i) bus_.drive(i).set_target_torque(0);
    }
    if (phase_ != CyclePhase::kIdle && phase_ != CyclePhase::kStopped) {
      rep_.commands_sent = bus_.send_commands(now);
      // A refused command frame is a lost command (lock-step: a different result).
      if (rep_.commands_sent != bus_.last_batch_size() && phase_ != CyclePhase::kSafe) {
        enter_safe(FaultCause::kSendFailed, 0, now);
        rep_.commands_sent = bus_.send_commands(now);
      }
    }
    obs_.section(CycleSection::kMonitor);
    if (!rep_.law_ran && law_part_set_) clear_law_part(rep_);  // as a value-initialised report
    law_part_set_ = rep_.law_ran;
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
  template <class Wait> const CycleReport<S>& run_once(std::uint64_t t_start_ns, Wait&& wait) {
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
  [[nodiscard]] const BaseEstimator<S>& estimator() const { return est_.base_estimator(); }
  [[nodiscard]] const JointObserver<S>& joint_observer() const { return est_.joint_observer(); }
  [[nodiscard]] const BaseEstimate<S>& estimate() const { return est_.estimate(); }
  /// The report of the cycle finish() ended (between begin() and finish(): being filled in,
  /// the law's part still the last cycle's).
  [[nodiscard]] const CycleReport<S>& report() const { return rep_; }
  /// Drives have reached the safe state (quick stop active / switch on disabled / fault).
  [[nodiscard]] bool drives_safe() const {
    for (std::size_t i = 0; i < kDriveCount; ++i) {
      if (bus_.drive(i).latest().state == hal::cia402::State::kOperationEnabled) return false;
    }
    return true;
  }
  /// Time the run (kRunning) started on the grid.
  [[nodiscard]] std::uint64_t run_t0_ns() const { return run_t0_ns_; }

 private:
  /// The port is read only in the phases whose checks read it, bus state first (the
  /// order check_faults always had: a port's bus_state() may update its counters).
  [[nodiscard]] PollInputs poll_inputs() const {
    PollInputs in{clock_.now_ns(), phase_};
    if (checks_run()) {
      in.bus = bus_.bus_state();
      const hal::CanLossCounters pc = loss_counters(bus_);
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

  /// Lock-step: the cycle ended (the platform's wall-clock bound) without every node's
  /// synchronous PDO: the first silent node of the table is named.
  void lockstep_incomplete(std::uint64_t now) {
    if (!sync_ok_) return;  // check_faults reports the refused SYNC
    if (rep_.node_frames == 0) return enter_safe(FaultCause::kPlantNotAnswering, 0, now);
    const bool named = any_node([&](auto k) {
      if ((rep_.arrived_mask & kArrivalBit<k()>) != 0) return false;
      enter_safe(kNodes[k()].role == NodeRole::kDrive ? FaultCause::kPdoMissing : FaultCause::kGaugeStale,
                 kNodes[k()].id, now);
      return true;
    });
    if (!named) enter_safe(FaultCause::kGaugeStale, hal::canopen::kGaugeNodeId, now);
  }

  void enter_safe(FaultCause c, std::uint8_t node, std::uint64_t now, Fault law = Fault::kNone,
                  std::uint16_t code = 0) {
    if (fault_.cause == FaultCause::kNone) fault_ = {c, node, law, code, now, cycles_};
    phase_ = CyclePhase::kSafe;
    for (std::size_t i = 0; i < kDriveCount; ++i) {
      bus_.drive(i).set_target_torque(0);
      bus_.drive(i).quick_stop();
    }
  }

  /// in: poll_inputs() of this poll (time, bus state, port counters).
  void check_faults(const PollInputs& in) {
    if (!checks_run()) return;
    const Detected d = monitor_.check(bus_, in, sync_ok_, rep_.arrived_mask, t_start_ns_, cfg_);
    if (d.cause != FaultCause::kNone) enter_safe(d.cause, d.node, in.now_ns, Fault::kNone, d.emcy_code);
  }

  void enabling(std::uint64_t now) {
    if (!phase_t0_set_) {
      phase_t0_ns_ = t_start_ns_;
      phase_t0_set_ = true;
    }
    std::uint8_t first_missing = 0;
    any_node([&](auto k) {
      if (node_device<k()>(bus_).evaluate(now).usable) return false;
      first_missing = kNodes[k()].id;
      return true;
    });
    if (first_missing == 0 && rep_.all_arrived) {
      phase_ = CyclePhase::kRunning;
      run_t0_ns_ = t_start_ns_;
      running(now);
      return;
    }
    if (t_start_ns_ - phase_t0_ns_ > cfg_.enable_timeout_ns) enter_safe(FaultCause::kEnableTimeout, first_missing, now);
  }

  void stopping() {
    if (!phase_t0_set_) {
      phase_t0_ns_ = t_start_ns_;
      phase_t0_set_ = true;
    }
    bool all = true;
    for (std::size_t i = 0; i < kDriveCount; ++i) {
      const auto s = bus_.drive(i).latest().state;
      all = all && (s == hal::cia402::State::kSwitchOnDisabled || s == hal::cia402::State::kReadyToSwitchOn);
    }
    if (all || t_start_ns_ - phase_t0_ns_ > cfg_.disable_timeout_ns) {
      phase_ = CyclePhase::kStopped;
    }
  }

  /// The running cycle: feedback -> estimate -> law -> the drives' target torques.
  void running(std::uint64_t now) {
    obs_.section(CycleSection::kEstimate);
    if constexpr (kIsFixed<S>) fx::clear_status();  // a saturation from here on faults this cycle
    // The drives' feedback as received (raw CAN integers -> SI, fw/raw_units.hpp), the
    // measurement and the law's output: made in the report (it holds all of them), no
    // copies per cycle.
    Vec3<Angle_rad<S>>& q_meas = rep_.q_meas_rad;
    Vec3<Rate_rad_s<S>>& qd_meas = rep_.qd_meas_rad_s;
    for (std::size_t i = 0; i < kDriveCount; ++i) {
      const auto& s = bus_.drive(i).latest();
      q_meas[static_cast<int>(i)] = position_rad<Angle_rad<S>>(s.position_counts);
      qd_meas[static_cast<int>(i)] = velocity_rad_s<Rate_rad_s<S>>(s.velocity_lsb);
    }
    // The joint observer, the model at the estimated joint state, the base estimator.
    Measurement<S>& m = rep_.meas;
    est_.joints(rep_.arrived_mask, q_meas, qd_meas, cfg_.control.joint_speed_limit_rad_s, m);
    const auto& g = bus_.gauge().latest();
    const bool have_gauge = (rep_.arrived_mask & kGaugeArrivalBit) != 0;
    const Deflection_m<S> y = deflection_m<Deflection_m<S>>(g.deflection_lsb);
    rep_.gauge_m = y;
    const ModelTerms<S> mt = compute_model(cfg_.arm, est_.bodies(), m.q_rad, m.qd_rad_s);
    est_.base(m, mt, have_gauge, y);

    obs_.section(CycleSection::kLaw);
    const Time_s<S> t_s = time_s<Time_s<S>>(t_start_ns_ - run_t0_ns_);
    // st_ was control_prepare'd at enable(); the model's tip: no second sincos.
    if (run_cycles_ == 0) control_start(st_, m, mt.tip_m);
    ControlOutput<S>& out = rep_.out;
    control_step_into(cfg_.arm, cfg_.control, st_, m, t_s, mt, out);
    ++run_cycles_;
    rep_.law_ran = true;
    rep_.t_s = t_s;
    obs_.section(CycleSection::kTransmit);
    const bool law_fault = out.mode == Mode::kFault;
    est_.commanded(out.qdd_ref_rad_s2, law_fault);
    if (law_fault) return enter_safe(FaultCause::kControlLaw, 0, now, out.fault);
    for (std::size_t i = 0; i < kDriveCount; ++i) {
      bus_.drive(i).set_target_torque(torque_permille(out.tau_Nm[static_cast<int>(i)]));
    }
  }

  Bus& bus_;
  const hal::Clock& clock_;
  [[no_unique_address]] Observer obs_{};
  CycleConfig<S> cfg_;
  CycleEstimator<S> est_;
  CycleMonitor monitor_{};
  ControllerState<S> st_{};
  CyclePhase phase_ = CyclePhase::kIdle;
  CycleFault fault_{};
  CycleReport<S> rep_{};
  bool law_part_set_ = false;  ///< rep_'s law part is not zero (a cycle ran the law since it was cleared)
  std::uint64_t safe_cycles_ = 0;
  bool safe_silent_ = false;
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

namespace detail {
/// fw::Cycle's master, a base so that it is constructed before the BasicCycle that uses it.
struct OwnedMaster {
  hal::canopen::Master master;
};
}  // namespace detail

/// The cycle with its own hal::canopen::Master on the platform's CanPort.
template <class S, class Observer = NoCycleObserver>
class Cycle : private detail::OwnedMaster, public BasicCycle<S, hal::canopen::Master, Observer> {
  using Base = BasicCycle<S, hal::canopen::Master, Observer>;

 public:
  Cycle(hal::CanPort& port, const hal::Clock& clock, const CycleConfig<S>& cfg)
      : OwnedMaster{hal::canopen::Master(port, cfg.period_ns)}, Base(OwnedMaster::master, clock, cfg) {}
  /// With prepared observers (BasicCycle's second constructor).
  Cycle(hal::CanPort& port, const hal::Clock& clock, const CycleConfig<S>& cfg, const Estimators<S>& estimators)
      : OwnedMaster{hal::canopen::Master(port, cfg.period_ns)}, Base(OwnedMaster::master, clock, cfg, estimators) {}

  [[nodiscard]] hal::canopen::Master& master() { return OwnedMaster::master; }
  [[nodiscard]] const hal::canopen::Master& master() const { return OwnedMaster::master; }
};

}  // namespace flexarm::fw
