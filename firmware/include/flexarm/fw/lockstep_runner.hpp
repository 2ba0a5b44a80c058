// The controller loop, the one for every platform: start-up (fw::Startup), fw::Cycle<S>
// on the period grid until the motion + hold is over (stop, disable) or a fault (safe
// phase), NMT enter pre-operational. Lock-step (LockstepRunConfig::lockstep, simulated
// time: cycle k at t0 + k period) or real time on the platform's wall clock (the collect
// deadline of the cycle). No heap, no std::function, no OS: the host parts of a run
// (scenario configuration, recorder, metrics) are the caller's, through on_cycle.
// Used by the board images (firmware/board/cortex_m4f/target_main.cpp), flexarm-trace-replay
// (tools/trace_replay), flexarm-ctl and flexarm-sim --transport canopen (both through
// ctl::run_controller, can_bridge/ctl_loop), so that all run the same sequence of Cycle
// calls. docs/cross.md "The whole cycle on two boards", docs/hil.md "Controller side".
//
// Platform (template): fw::LoopPlatform (controller_loop.hpp): wall_ns(),
// wait_readable(timeout_ns), sleep_until(abs_ns); optionally stop_requested(),
// kernel_calls(), cycle_start(t_ns) (called before every cycle: a board waits there for
// its SysTick slot; it does not change simulated time or anything the cycle sees).
// A replay's wall clock is virtual: waiting for a frame the trace does not have lets the
// whole timeout pass.
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>

#include "flexarm/fw/controller_loop.hpp"
#include "flexarm/fw/cycle.hpp"
#include "flexarm/fw/run_end.hpp"
#include "flexarm/fw/scalar.hpp"
#include "flexarm/fw/startup.hpp"
#include "flexarm/hal/can.hpp"
#include "flexarm/hal/clock.hpp"

namespace flexarm::fw {

struct LockstepRunConfig {
  /// Lock-step (simulated time, received frames restamped with it; each cycle waits for
  /// its feedback up to plant_timeout_ns of wall time in all) or real time (the platform's
  /// wall clock, the cycle's collect deadline; flexarm-ctl --mode realtime).
  bool lockstep = true;
  std::uint64_t plant_timeout_ns = 5'000'000'000ULL;  ///< flexarm-ctl --timeout-ms
  /// Safe phase: wall-clock wait per cycle for the drives' answers (nothing is recorded
  /// any more, so this is not a lock-step bound: a slow answer only ends the phase
  /// sooner). With fw::kSafeMaxCycles it bounds the safe phase: <= 50 x 20 ms of waiting.
  std::uint64_t safe_wait_ns = 20'000'000ULL;
  double scenario_duration_s = 3.5;  ///< SimConfig scenario.duration_s
  double hold_s = 1.0;               ///< SimConfig hold_s
  /// The same two in ns, for the fixed-point family (its stop test is integer: no floating
  /// point in the image); keep them equal to the two above.
  std::uint64_t scenario_duration_ns = 3'500'000'000ULL;
  std::uint64_t hold_ns = 1'000'000'000ULL;
  StartupParams startup = [] {
    StartupParams p{};
    p.reset_communication = true;  // ctl::startup_params()
    return p;
  }();
};

struct LockstepRunResult {
  bool started = false;
  bool interrupted = false;      ///< stop requested during start-up (then nothing ran)
  StartupError startup_error{};  ///< !started && !interrupted
  std::uint64_t cycles = 0, run_cycles = 0, overruns = 0, skipped_slots = 0, incomplete_cycles = 0, safe_cycles = 0;
  bool faulted = false;
  CycleFault fault{};
};

/// The stop test at t_ns (ns since the run started): t > max(scenario duration, plan end)
/// + hold + half a period (fw::hold_is_over: in double for double and float, so both stop
/// at the same cycle; the fixed-point family's exact integer form, no floating point).
template <class S>
[[nodiscard]] bool stop_test_ns(std::uint64_t t_ns, const Quintic<S>& plan, const LockstepRunConfig& rc,
                                std::uint64_t period_ns) {
  if constexpr (kIsFixed<S>) {
    // Exact integer form (the double test cannot tie: the plan end is dyadic, the grid
    // plus 1.0005 s is not): t_ns - hold - period / 2 > end, end = max(duration, t0 + T).
    using T = Time_s<S>;
    constexpr int kE = T::kExponent;
    static_assert(kE < 0 && kE > -32, "Time_s: a fractional format");
    const std::int64_t lhs = static_cast<std::int64_t>(t_ns) - static_cast<std::int64_t>(rc.hold_ns) -
                             static_cast<std::int64_t>(period_ns / 2);
    if (lhs <= static_cast<std::int64_t>(rc.scenario_duration_ns)) return false;
    const std::int64_t raw_end = static_cast<std::int64_t>(plan.t0_s.raw()) + plan.duration_s.raw();
    // lhs ns > raw_end * 2^E s  <=>  lhs * 2^-E > raw_end * 1e9
    return (lhs << -kE) > raw_end * 1'000'000'000LL;
  } else {
    // The recorded time in double from the cycle's clock (ctl::run_controller records it).
    return hold_is_over(time_s<double>(t_ns), rc.scenario_duration_s, plan, rc.hold_s,
                        static_cast<double>(period_ns) / 1e9);
  }
}

/// The end of the range stop_test_ns is defined on (and stop_threshold_ns's "never"):
/// 2^62 ns (~146 years) in double and float; for the fixed-point family 2^(62 + E) ns, E
/// Time_s's exponent, where its integer test's shift stays in range (2^37 ns = 137 s for
/// E = -25, beyond the 64 s a Time_s holds).
template <class S>
inline constexpr std::uint64_t kStopNeverNs = [] {
  if constexpr (kIsFixed<S>) {
    return std::uint64_t{1} << (62 + Time_s<S>::kExponent);
  } else {
    return std::uint64_t{1} << 62U;
  }
}();

/// The first t in [0, never] at which holds(t) is true, for a test that is false up to
/// some time and true from then on (never if it is not true before). Searched by bisection
/// in a bracket of +-8 around guess when that brackets it (a handful of tests), else in
/// the whole range (at most 63 tests).
template <class Holds>
[[nodiscard]] constexpr std::uint64_t first_true_ns(Holds&& holds, std::uint64_t guess, std::uint64_t never) {
  if (!holds(never)) return never;
  if (holds(0)) return 0;
  std::uint64_t lo = 0;  // !holds(lo), holds(hi)
  std::uint64_t hi = never;
  const std::uint64_t g = std::min(guess, never);
  const std::uint64_t glo = g > 8 ? g - 8 : 0;
  const std::uint64_t ghi = std::min(g + 8, never);
  if (!holds(glo) && holds(ghi)) {
    lo = glo;
    hi = ghi;
  }
  while (hi - lo > 1) {
    const std::uint64_t mid = lo + (hi - lo) / 2;
    (holds(mid) ? hi : lo) = mid;
  }
  return hi;
}

/// The first t_ns at which stop_test_ns holds for this plan: stop_test_ns(t) == (t >=
/// stop_threshold_ns) for every t below the family's kStopNeverNs (tests/unit/cycle/lockstep_test.cpp,
/// every slot of the fig7 run and the edges). The runner finds it once per plan, so the
/// cycle's stop test is one integer compare (no double arithmetic per cycle on a board).
template <class S>
[[nodiscard]] std::uint64_t stop_threshold_ns(const Quintic<S>& plan, const LockstepRunConfig& rc,
                                              std::uint64_t period_ns) {
  // The guess: the end in ns, from the same inputs (only where the search starts).
  std::uint64_t guess_ns = 0;
  if constexpr (kIsFixed<S>) {
    constexpr int kE = Time_s<S>::kExponent;  // as stop_test_ns: raw_end * 1e9 fits (two 32-bit raws)
    const std::int64_t raw_end = static_cast<std::int64_t>(plan.t0_s.raw()) + plan.duration_s.raw();
    const auto end_ns = static_cast<std::uint64_t>(raw_end <= 0 ? 0 : (raw_end * 1'000'000'000LL) >> -kE);
    guess_ns = std::max(rc.scenario_duration_ns, end_ns) + rc.hold_ns + period_ns / 2;
  } else {
    const double stop_s = std::max(rc.scenario_duration_s, to_double(plan.t0_s) + to_double(plan.duration_s)) +
                          rc.hold_s + 0.5 * (static_cast<double>(period_ns) / 1e9);
    guess_ns = stop_s > 0 && stop_s < 4e9 ? static_cast<std::uint64_t>(stop_s * 1e9) : 0;  // 4e18 ns < 2^62
  }
  return first_true_ns([&](std::uint64_t t) { return stop_test_ns(t, plan, rc, period_ns); }, guess_ns,
                       kStopNeverNs<S>);
}

/// The run is start() (start-up), step() per cycle until it returns false, then stop();
/// run() does all three. A board calls step() from its periodic interrupt. Port: the
/// platform port's type (LoopPort's Inner: a final class makes the calls to it direct).
template <class S, class Observer = NoCycleObserver, class Port = hal::CanPort> class LockstepRunner {
 public:
  LockstepRunner(Port& port, const CycleConfig<S>& cc, const LockstepRunConfig& rc)
      : restamp_(port, clock_), cycle_(restamp_, clock_, cc), rc_(rc) {}
  /// With prepared observers (Cycle's second constructor).
  LockstepRunner(Port& port, const CycleConfig<S>& cc, const LockstepRunConfig& rc, const Estimators<S>& estimators)
      : restamp_(port, clock_), cycle_(restamp_, clock_, cc, estimators), rc_(rc) {}

  [[nodiscard]] Cycle<S, Observer>& cycle() { return cycle_; }
  [[nodiscard]] const Cycle<S, Observer>& cycle() const { return cycle_; }
  /// The clock the cycle runs on (simulated time, or the wall clock in real time).
  [[nodiscard]] const hal::Clock& clock() const { return clock_; }
  /// What the loop measured in the last cycle (valid in on_cycle and after step()).
  [[nodiscard]] const CycleTiming& last_timing() const { return timing_; }
  /// CycleTiming::latency_ns of every cycle since start() (kept here, not in the result:
  /// a result is small enough to return on a board's stack).
  [[nodiscard]] const LogHistogram& latency() const { return latency_; }

  /// The whole run. on_cycle(const CycleReport<S>&) after every cycle.
  template <LoopPlatform Platform, class OnCycle> LockstepRunResult run(Platform& platform, OnCycle&& on_cycle) {
    if (!start(platform)) return res_;
    while (step(platform, on_cycle)) {
    }
    return stop();
  }

  /// Start-up (NMT, SDO configuration, boot-ups), then enable(): true if the start-up
  /// succeeded. Lock-step: one simulated millisecond per step; each step waits for the
  /// answer the sequencer is waiting for (boot-up, SDO response) up to the plant timeout.
  /// Only when nothing came that long does simulated time jump by the wall time that
  /// passed, so the sequencer's own timeouts (SDO 50 ms, boot 5 s) name the silent node.
  template <LoopPlatform Platform> bool start(Platform& platform) {
    res_ = LockstepRunResult{};
    latency_ = LogHistogram{};
    if (!rc_.lockstep) clock_.use_wall_clock(platform);
    auto& master = cycle_.master();
    Startup startup(master, rc_.startup);
    Startup::Status ss = Startup::Status::kBusy;
    for (;;) {
      master.send_heartbeat(clock_.now_ns());  // boot-up, then heartbeats; SYNC starts with the cycle
      master.receive();
      ss = startup.poll(clock_.now_ns());
      if (ss != Startup::Status::kBusy || stop_requested(platform)) break;
      if (rc_.lockstep) {
        if (!platform.wait_readable(rc_.plant_timeout_ns)) clock_.advance_ns(rc_.plant_timeout_ns);
        clock_.advance_ns(hal::canopen::kNsPerMs);
      } else {
        platform.wait_readable(hal::canopen::kNsPerMs);
        clock_.refresh();
      }
    }
    if (ss != Startup::Status::kDone) {
      if (stop_requested(platform))
        res_.interrupted = true;
      else
        res_.startup_error = startup.error();
      return false;
    }
    res_.started = true;
    const std::uint64_t period = cycle_.config().period_ns;
    t_ = rc_.lockstep ? ((clock_.now_ns() / period) + 1) * period : ((platform.wall_ns() / period) + 2) * period;
    cycle_.enable();
    return true;
  }

  /// One cycle at the next slot of the grid (after start()); on_cycle(report) after it
  /// (the observer: any callable; last_timing() has the cycle's measurements). False once
  /// the run is over (stopped, or the safe phase complete): then stop().
  template <LoopPlatform Platform, std::invocable<const CycleReport<S>&> OnCycle>
  bool step(Platform& platform, OnCycle&& on_cycle) {
    const std::uint64_t t = t_;
    if (stop_requested(platform) && !cycle_.faulted()) cycle_.external_fault(FaultCause::kStopRequested);
    const std::uint64_t calls0 = kernel_calls(platform);
    const std::uint64_t rx0 = restamp_.newest_rx_ns();
    if constexpr (requires { platform.cycle_start(t); }) platform.cycle_start(t);
    if (rc_.lockstep) {
      clock_.set_ns(t);
    } else {
      platform.sleep_until(t);
      clock_.at_least(t);
    }
    // Real time: latency from the slot (no clock read at the wake-up).
    const std::uint64_t w_sync = rc_.lockstep ? platform.wall_ns() : t;
    // Lock-step: the whole cycle waits for the plant at most plant_timeout_ns of wall
    // clock (a bound only a dead plant reaches); the cycle itself decides what an
    // incomplete cycle means (CycleConfig::lockstep). In the safe phase each cycle waits
    // at most safe_wait_ns for the drives' answer.
    const std::uint64_t bound = cycle_.phase() == CyclePhase::kSafe ? rc_.safe_wait_ns : rc_.plant_timeout_ns;
    const auto& rep = cycle_.run_once(t, [&](std::uint64_t deadline) {
      const std::uint64_t now = rc_.lockstep ? platform.wall_ns() : clock_.now_ns();
      if (stop_requested(platform)) {
        if (!cycle_.faulted()) cycle_.external_fault(FaultCause::kStopRequested);
        return false;
      }
      if (rc_.lockstep) {
        const std::uint64_t spent = now - w_sync;
        if (spent >= bound) return false;
        platform.wait_readable(bound - spent);
        return true;
      }
      if (now >= deadline) return false;
      // A wait that timed out ended at the deadline or later: that is the time now.
      if (!platform.wait_readable(deadline - now)) clock_.at_least(deadline);
      return true;
    });
    const std::uint64_t w_end = rc_.lockstep ? platform.wall_ns() : clock_.now_ns();
    // Every field assigned (as CycleTiming{} and then these: no memset of the struct).
    timing_.latency_ns = w_end - w_sync;
    timing_.counted = rep.phase != CyclePhase::kSafe;
    timing_.kernel_calls = 0;
    timing_.has_compute = false;
    timing_.compute_ns = 0;
    if (timing_.counted) {
      timing_.kernel_calls = kernel_calls(platform) - calls0;
      const std::uint64_t rx = restamp_.newest_rx_ns();
      timing_.has_compute = !rc_.lockstep && rx > rx0 && w_end >= rx;
      if (timing_.has_compute) timing_.compute_ns = w_end - rx;
    }
    on_cycle(rep);
    latency_.add(timing_.latency_ns);
    if (rep.law_ran && stop_due(rep.t_start_ns - cycle_.run_t0_ns())) cycle_.request_stop();
    if (cycle_.phase() == CyclePhase::kStopped || cycle_.safe_complete()) return false;
    t_ = cycle_.next_start_ns();
    return true;
  }

  /// After the last step(): NMT enter pre-operational; the run's result.
  LockstepRunResult stop() {
    cycle_.master().nmt(hal::canopen::NmtCommand::kEnterPreOperational, 0);
    res_.cycles = cycle_.cycles();
    res_.run_cycles = cycle_.run_cycles();
    res_.overruns = cycle_.overruns();
    res_.skipped_slots = cycle_.skipped_slots();
    res_.incomplete_cycles = cycle_.incomplete_cycles();
    res_.safe_cycles = cycle_.safe_cycles();
    res_.faulted = cycle_.faulted();
    res_.fault = cycle_.fault();
    return res_;
  }

 private:
  /// The stop test of this cycle's time (ns since the run started): stop_test_ns, as one
  /// integer compare with its first true time, found again only when the plan changed.
  [[nodiscard]] bool stop_due(std::uint64_t t_ns) {
    const auto& plan = cycle_.controller().plan;
    // The test reads only these two of the plan (equal values: the same answer at every t).
    if (!stop_known_ || !(plan.t0_s == stop_t0_s_) || !(plan.duration_s == stop_duration_s_)) {
      stop_ns_ = stop_threshold_ns(plan, rc_, cycle_.config().period_ns);
      stop_t0_s_ = plan.t0_s;
      stop_duration_s_ = plan.duration_s;
      stop_known_ = true;
    }
    return t_ns >= stop_ns_;
  }

  LoopClock clock_;         ///< simulated time; real time: the platform's wall clock (start())
  LoopPort<Port> restamp_;  ///< lock-step: restamps received frames with clock_
  Cycle<S, Observer> cycle_;
  LockstepRunConfig rc_;
  LockstepRunResult res_{};
  std::uint64_t t_ = 0;  ///< the next cycle's slot
  // stop_due(): the first stop time of the plan (t0, duration) it was found for.
  bool stop_known_ = false;
  std::uint64_t stop_ns_ = 0;
  Time_s<S> stop_t0_s_{};
  Time_s<S> stop_duration_s_{};
  CycleTiming timing_{};
  LogHistogram latency_{};
};

/// The replay platform: a virtual wall clock; a frame is "readable" when the trace port
/// has one due; waiting for one it does not have lets the whole timeout pass.
template <class Port> class TraceReplayPlatform {
 public:
  explicit TraceReplayPlatform(Port& port) : port_(port) {}
  [[nodiscard]] std::uint64_t wall_ns() const { return w_; }
  bool wait_readable(std::uint64_t timeout_ns) {
    port_.note_wait();
    if (port_.ready()) return true;
    w_ += timeout_ns;
    return port_.ready();
  }
  void sleep_until(std::uint64_t abs_ns) { w_ = std::max(w_, abs_ns); }

 private:
  Port& port_;
  std::uint64_t w_ = 0;
};

}  // namespace flexarm::fw
