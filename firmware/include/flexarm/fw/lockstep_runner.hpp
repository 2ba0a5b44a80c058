// The lock-step controller loop of flexarm-ctl (can_bridge/ctl/ctl_loop.cpp,
// run_controller_as with LoopConfig::lockstep) without the host parts (recorder, vectors,
// std::function, heap): start-up on simulated time, fw::Cycle<S> on the 1 ms grid until the
// motion + hold is over (stop, disable) or a fault (safe phase), NMT enter pre-operational.
// Used by the trace replays (host: tools/trace_replay, board: firmware/board/*/replay_main.cpp)
// so that both run the same sequence of Cycle calls as flexarm-ctl did when it recorded
// the trace. docs/cross.md "The whole cycle on two boards".
//
// Platform (template): wall_ns() -> uint64 and wait_readable(timeout_ns) -> bool, as
// ctl::Platform (a replay's wall clock is virtual: waiting for a frame the trace does not
// have lets the whole timeout pass, as InProcessPlatform does); optionally
// cycle_start(t_ns), called before every cycle (a board waits there for its SysTick slot;
// it does not change simulated time or anything the cycle sees).
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>

#include "flexarm/fw/cycle.hpp"
#include "flexarm/fw/run_end.hpp"
#include "flexarm/fw/scalar.hpp"
#include "flexarm/fw/startup.hpp"
#include "flexarm/hal/can.hpp"
#include "flexarm/hal/clock.hpp"

namespace flexarm::fw {

/// Lock-step: received frames get the simulated time, so every monitor runs on one time
/// base (the runner here and flexarm-ctl's lock-step loop, ctl_loop.cpp).
class RestampPort final : public hal::CanPort {
 public:
  RestampPort(hal::CanPort& inner, const hal::Clock& clock) : inner_(inner), clock_(clock) {}
  std::size_t send(std::span<const hal::CanFrame> frames) override { return inner_.send(frames); }
  std::size_t receive(std::span<hal::RxFrame> out) override {
    const std::size_t n = inner_.receive(out);
    if (n == 0) return 0;
    const std::uint64_t t = clock_.now_ns();  // one time for the whole burst: the clock does not move during a call
    for (std::size_t i = 0; i < n; ++i) out[i].t_ns = t;
    return n;
  }
  [[nodiscard]] hal::CanBusState bus_state() override { return inner_.bus_state(); }
  [[nodiscard]] hal::CanPortCounters counters() const override { return inner_.counters(); }

 private:
  hal::CanPort& inner_;
  const hal::Clock& clock_;
};

struct LockstepRunConfig {
  std::uint64_t plant_timeout_ns = 5'000'000'000ULL;  ///< flexarm-ctl --timeout-ms
  std::uint64_t safe_wait_ns = 20'000'000ULL;         ///< ctl_loop.cpp kSafeWait_ns
  double scenario_duration_s = 3.5;                   ///< SimConfig scenario.duration_s
  double hold_s = 1.0;                                ///< SimConfig hold_s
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
  StartupError startup_error{};
  std::uint64_t cycles = 0, run_cycles = 0, overruns = 0, incomplete_cycles = 0, safe_cycles = 0;
  bool faulted = false;
  CycleFault fault{};
};

/// The run is start() (start-up), step() per cycle until it returns false, then stop();
/// run() does all three. A board calls step() from its periodic interrupt.
template <class S, class Observer = NoCycleObserver>
class LockstepRunner {
 public:
  LockstepRunner(hal::CanPort& port, const CycleConfig<S>& cc, const LockstepRunConfig& rc)
      : restamp_(port, clock_), cycle_(restamp_, clock_, cc), rc_(rc) {
    init_period_s();
  }
  /// With prepared observers (Cycle's second constructor).
  LockstepRunner(hal::CanPort& port, const CycleConfig<S>& cc, const LockstepRunConfig& rc,
                 const Estimators<S>& estimators)
      : restamp_(port, clock_), cycle_(restamp_, clock_, cc, estimators), rc_(rc) {
    init_period_s();
  }

  [[nodiscard]] Cycle<S, Observer>& cycle() { return cycle_; }

  /// The whole run. on_cycle(const CycleReport<S>&) after every cycle.
  template <class Platform, class OnCycle>
  LockstepRunResult run(Platform& platform, OnCycle&& on_cycle) {
    if (!start(platform)) return res_;
    while (step(platform, on_cycle)) {
    }
    return stop();
  }

  /// Start-up on simulated time (NMT, SDO configuration, boot-ups), then enable(): true
  /// if the start-up succeeded.
  template <class Platform>
  bool start(Platform& platform) {
    res_ = LockstepRunResult{};
    auto& master = cycle_.master();
    Startup startup(master, rc_.startup);
    Startup::Status ss = Startup::Status::kBusy;
    for (;;) {
      master.send_heartbeat(clock_.now_ns());
      master.receive();
      ss = startup.poll(clock_.now_ns());
      if (ss != Startup::Status::kBusy) break;
      if (!platform.wait_readable(rc_.plant_timeout_ns)) clock_.advance_ns(rc_.plant_timeout_ns);
      clock_.advance_ns(hal::canopen::kNsPerMs);
    }
    if (ss != Startup::Status::kDone) {
      res_.startup_error = startup.error();
      return false;
    }
    res_.started = true;
    const std::uint64_t period = cycle_.config().period_ns;
    t_ = ((clock_.now_ns() / period) + 1) * period;
    cycle_.enable();
    return true;
  }

  /// One cycle at the next slot of the grid (after start()); on_cycle(report) after it.
  /// False once the run is over (stopped, or the safe phase complete): then stop().
  template <class Platform, class OnCycle>
  bool step(Platform& platform, OnCycle&& on_cycle) {
    const std::uint64_t t = t_;
    if constexpr (requires { platform.cycle_start(t); }) platform.cycle_start(t);
    clock_.set_ns(t);
    const std::uint64_t w_sync = platform.wall_ns();
    const std::uint64_t bound = cycle_.phase() == CyclePhase::kSafe ? rc_.safe_wait_ns : rc_.plant_timeout_ns;
    const auto& rep = cycle_.run_once(t, [&](std::uint64_t) {
      const std::uint64_t spent = platform.wall_ns() - w_sync;
      if (spent >= bound) return false;
      platform.wait_readable(bound - spent);
      return true;
    });
    on_cycle(rep);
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
    res_.incomplete_cycles = cycle_.incomplete_cycles();
    res_.safe_cycles = cycle_.safe_cycles();
    res_.faulted = cycle_.faulted();
    res_.fault = cycle_.fault();
    return res_;
  }

 private:
  /// ctl_loop.cpp's stop test: t > max(scenario duration, plan end) + hold + half a period (fw::hold_is_over).
  [[nodiscard]] bool stop_due(std::uint64_t t_ns) const {
    const auto& plan = cycle_.controller().plan;
    if constexpr (kIsFixed<S>) {
      // Exact integer form (the double test cannot tie: the plan end is dyadic, the grid
      // plus 1.0005 s is not): t_ns - hold - period / 2 > end, end = max(duration, t0 + T).
      using T = Time_s<S>;
      constexpr int kE = T::kExponent;
      static_assert(kE < 0 && kE > -32, "Time_s: a fractional format");
      const std::int64_t lhs = static_cast<std::int64_t>(t_ns) - static_cast<std::int64_t>(rc_.hold_ns) -
                               static_cast<std::int64_t>(cycle_.config().period_ns / 2);
      if (lhs <= static_cast<std::int64_t>(rc_.scenario_duration_ns)) return false;
      const std::int64_t raw_end = static_cast<std::int64_t>(plan.t0_s.raw()) + plan.duration_s.raw();
      // lhs ns > raw_end * 2^E s  <=>  lhs * 2^-E > raw_end * 1e9
      return (lhs << -kE) > raw_end * 1'000'000'000LL;
    } else {
      // As ctl_loop.cpp: the recorded time in double from the cycle's clock.
      return hold_is_over(time_s<double>(t_ns), rc_.scenario_duration_s, plan, rc_.hold_s, period_s_);
    }
  }

  /// The period in seconds for the double stop test, once (the same division stop_due
  /// made every cycle); not for the fixed-point family, whose image has no floating point.
  void init_period_s() {
    if constexpr (!kIsFixed<S>) period_s_ = static_cast<double>(cycle_.config().period_ns) / 1e9;
  }

  hal::ManualClock clock_;
  RestampPort restamp_;
  Cycle<S, Observer> cycle_;
  LockstepRunConfig rc_;
  LockstepRunResult res_{};
  std::uint64_t t_ = 0;  ///< the next cycle's slot
  double period_s_ = 0;  ///< init_period_s()
};

/// The replay platform: a virtual wall clock; a frame is "readable" when the trace port
/// has one due; waiting for one it does not have lets the whole timeout pass.
template <class Port>
class TraceReplayPlatform {
 public:
  explicit TraceReplayPlatform(Port& port) : port_(port) {}
  [[nodiscard]] std::uint64_t wall_ns() const { return w_; }
  bool wait_readable(std::uint64_t timeout_ns) {
    port_.note_wait();
    if (port_.ready()) return true;
    w_ += timeout_ns;
    return port_.ready();
  }

 private:
  Port& port_;
  std::uint64_t w_ = 0;
};

}  // namespace flexarm::fw
