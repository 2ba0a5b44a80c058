// The parts of the controller loop (fw::LockstepRunner, lockstep_runner.hpp) that are not
// the sequence of Cycle calls: what the loop needs from its platform (LoopPlatform), the
// clock and the port adapter the cycle runs on in either mode (LoopClock, LoopPort), and
// the fixed-size histogram the loop keeps its per-cycle latency in (LogHistogram). OS-free
// and heap-free: the same loop runs on a board (firmware/board/*), in flexarm-trace-replay,
// in flexarm-ctl (SocketCAN) and in flexarm-sim --transport canopen (in-process).
// docs/architecture.md "One cycle", docs/hil.md "Controller side".
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>

#include "flexarm/hal/can.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/clock.hpp"

namespace flexarm::fw {

/// What the loop needs from its platform. Required: the wall clock, waiting for frames,
/// sleeping until a wall time (real time only; a lock-step platform may just move its
/// virtual clock). Optional, detected at compile time: stop_requested() (a stop request
/// puts the cycle into the safe phase; start-up ends as interrupted), kernel_calls() (the
/// system calls made so far, sampled per cycle) and cycle_start(t_ns) (before every cycle;
/// a board waits there for its tick: it changes nothing the cycle sees).
template <class P>
concept LoopPlatform = requires(P& p, const P& cp, std::uint64_t t) {
  { cp.wall_ns() } -> std::convertible_to<std::uint64_t>;
  { p.wait_readable(t) } -> std::convertible_to<bool>;
  p.sleep_until(t);
};

template <class P> [[nodiscard]] bool stop_requested(const P& p) {
  if constexpr (requires { p.stop_requested(); }) {
    return p.stop_requested();
  } else {
    return false;
  }
}

template <class P> [[nodiscard]] std::uint64_t kernel_calls(const P& p) {
  if constexpr (requires { p.kernel_calls(); }) {
    return p.kernel_calls();
  } else {
    return 0;
  }
}

/// The clock the cycle and the start-up run on. Lock-step: simulated time, set by the loop
/// (set_ns / advance_ns, as hal::ManualClock). Real time: the platform's wall clock, read
/// once per cycle (docs/hil.md "System-call budget"): between reads it returns a lower
/// bound of the time (the slot the cycle woke for, or the newest kernel receive stamp).
/// The one read is the first now_ns() after refresh(), i.e. after the command batch went
/// out (LoopPort::send), which is the end time Cycle::finish() checks for an overrun.
class LoopClock final : public hal::Clock {
 public:
  [[nodiscard]] std::uint64_t now_ns() const override {
    if (read_ != nullptr && stale_) {
      t_ = std::max(t_, read_(platform_));
      stale_ = false;
    }
    return t_;
  }
  /// Real time from here on: the wall clock of platform (which outlives the clock).
  template <class P> void use_wall_clock(const P& platform) {
    platform_ = &platform;
    read_ = [](const void* p) -> std::uint64_t { return static_cast<const P*>(p)->wall_ns(); };
    stale_ = true;
  }
  [[nodiscard]] bool real_time() const { return read_ != nullptr; }
  void set_ns(std::uint64_t t_ns) { t_ = t_ns; }
  void advance_ns(std::uint64_t dt_ns) { t_ += dt_ns; }
  /// Real time: the next now_ns() reads the wall clock.
  void refresh() { stale_ = true; }
  void at_least(std::uint64_t t_ns) { t_ = std::max(t_, t_ns); }

 private:
  const void* platform_ = nullptr;
  std::uint64_t (*read_)(const void*) = nullptr;
  mutable std::uint64_t t_ = 0;
  mutable bool stale_ = true;
};

/// The port the cycle runs on. Lock-step: received frames get the simulated time, so
/// every monitor runs on one time base. Real time: receive stamps advance the clock, a
/// command batch (RPDO1/RPDO2) refreshes it, and the newest receive stamp is kept (the
/// compute time of a cycle). Inner: the platform port's type, when the platform knows it
/// (a board's final driver class): the calls to it are then direct, inlined into these,
/// so the cycle pays one virtual port layer instead of two; hal::CanPort (the default)
/// for a port known only by its interface (flexarm-ctl, the simulator).
template <class Inner = hal::CanPort> class LoopPort final : public hal::CanPort {
  static_assert(std::derived_from<Inner, hal::CanPort>);

 public:
  LoopPort(Inner& inner, LoopClock& clock) : inner_(inner), clock_(clock) {}
  std::size_t send(std::span<const hal::CanFrame> frames) override {
    const std::size_t n = inner_.send(frames);
    if (clock_.real_time()) {
      for (const hal::CanFrame& f : frames) {
        if (f.id > hal::canopen::cob::kRpdo1 && f.id < hal::canopen::cob::kRpdo2 + 0x80) {
          clock_.refresh();
          break;
        }
      }
    }
    return n;
  }
  std::size_t receive(std::span<hal::RxFrame> out) override {
    if constexpr (requires(std::uint64_t t) { inner_.receive_stamped(out, t); }) {
      // A port that stamps as it copies (hal::BasicTraceCanPort): one pass over the frames.
      if (!clock_.real_time()) return inner_.receive_stamped(out, clock_.now_ns());
    }
    const std::size_t n = inner_.receive(out);
    if (!clock_.real_time()) {
      if (n == 0) return 0;
      const std::uint64_t t =
          clock_.now_ns();  // one time for the whole burst: simulated time does not move during a call
      for (std::size_t i = 0; i < n; ++i) out[i].t_ns = t;
      return n;
    }
    for (std::size_t i = 0; i < n; ++i) newest_rx_ns_ = std::max(newest_rx_ns_, out[i].t_ns);
    clock_.at_least(newest_rx_ns_);
    return n;
  }
  [[nodiscard]] hal::CanBusState bus_state() override { return inner_.bus_state(); }
  [[nodiscard]] hal::CanPortCounters counters() const override { return inner_.counters(); }
  [[nodiscard]] hal::CanLossCounters loss_counters() const override { return inner_.loss_counters(); }
  /// Real time: the newest kernel receive stamp so far (0 in lock-step).
  [[nodiscard]] std::uint64_t newest_rx_ns() const { return newest_rx_ns_; }

 private:
  Inner& inner_;
  LoopClock& clock_;
  std::uint64_t newest_rx_ns_ = 0;
};

/// A fixed-size histogram of unsigned values (ns, counts): exact below 64, above that 32
/// buckets per power of two (a value is reported as its bucket's lower end, at most 1/32
/// below it). Count, sum and maximum are exact. Replaces a per-cycle vector: the storage
/// does not grow with the run (1920 buckets, 7.5 KiB).
class LogHistogram {
 public:
  static constexpr unsigned kSubBits = 5;                          ///< 2^5 buckets per octave
  static constexpr std::size_t kSub = std::size_t{1} << kSubBits;  ///< buckets per octave
  static constexpr std::size_t kExact = 2 * kSub;                  ///< values below are exact
  static constexpr std::size_t kBins = kExact + (std::size_t{64} - kSubBits - 1) * kSub;

  void add(std::uint64_t v) {
    ++bins_[index(v)];
    ++count_;
    sum_ += v;
    max_ = std::max(max_, v);
  }
  [[nodiscard]] std::uint64_t count() const { return count_; }
  [[nodiscard]] std::uint64_t max() const { return max_; }
  [[nodiscard]] double mean() const {
    return count_ == 0 ? 0.0 : static_cast<double>(sum_) / static_cast<double>(count_);
  }
  /// The nearest-rank value at fraction p of the sorted values (rank round(p (n - 1)),
  /// 0-based), as the lower end of its bucket; 0 when empty.
  [[nodiscard]] std::uint64_t percentile(double p) const {
    if (count_ == 0) return 0;
    const auto rank = static_cast<std::uint64_t>(std::llround(p * static_cast<double>(count_ - 1)));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < kBins; ++i) {
      seen += bins_[i];
      if (seen > rank) return std::min(lower(i), max_);
    }
    return max_;
  }

  /// The bucket of v, and the smallest value of bucket i (pure; tested).
  [[nodiscard]] static constexpr std::size_t index(std::uint64_t v) {
    if (v < kExact) return static_cast<std::size_t>(v);
    const std::size_t shift = static_cast<std::size_t>(std::bit_width(v)) - (kSubBits + 1);  // >= 1
    const auto top = static_cast<std::size_t>(v >> shift);                                   // [32, 64)
    return kExact + (shift - 1) * kSub + (top - kSub);
  }
  [[nodiscard]] static constexpr std::uint64_t lower(std::size_t i) {
    if (i < kExact) return i;
    const std::size_t k = i - kExact;
    const std::size_t shift = (k >> kSubBits) + 1;
    const std::uint64_t top = (k & (kSub - 1)) + kSub;
    return top << shift;
  }

 private:
  std::array<std::uint32_t, kBins> bins_{};
  std::uint64_t count_ = 0, sum_ = 0, max_ = 0;
};
static_assert(LogHistogram::index(~std::uint64_t{0}) == LogHistogram::kBins - 1);
static_assert(LogHistogram::lower(LogHistogram::index(1000)) <= 1000);

/// What the loop measured in one cycle (LockstepRunner::last_timing()).
struct CycleTiming {
  /// Lock-step: wall clock before the SYNC send to after the commands; real time: from
  /// the cycle's slot (its SYNC's planned time) to after the commands.
  std::uint64_t latency_ns = 0;
  /// The cycle is outside the safe phase (enabling, running, stopping: the 1 kHz path).
  bool counted = false;
  /// LoopPlatform::kernel_calls() made in the cycle (wake-up to commands sent).
  std::uint64_t kernel_calls = 0;
  /// Real time, a counted cycle with feedback: newest kernel receive stamp of the cycle to
  /// after the commands (waking up, receiving, estimator, control law, sending).
  bool has_compute = false;
  std::uint64_t compute_ns = 0;
};

}  // namespace flexarm::fw
