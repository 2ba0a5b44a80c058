// Monotonic clock interface. Every timeout in hal/ and firmware/ reads time through
// this (or takes a time argument), so timeouts are tested without sleeping.
#pragma once

#include <cstdint>

namespace flexarm::hal {

class Clock {
 public:
  Clock() = default;
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;
  Clock(Clock&&) = delete;
  Clock& operator=(Clock&&) = delete;
  virtual ~Clock() = default;
  /// Monotonic time in nanoseconds since an arbitrary epoch.
  [[nodiscard]] virtual std::uint64_t now_ns() const = 0;
};

/// A clock the test (or the lock-step cycle) advances by hand.
class ManualClock final : public Clock {
 public:
  [[nodiscard]] std::uint64_t now_ns() const override { return t_ns_; }
  void set_ns(std::uint64_t t_ns) { t_ns_ = t_ns; }
  void advance_ns(std::uint64_t dt_ns) { t_ns_ += dt_ns; }

 private:
  std::uint64_t t_ns_ = 0;
};

}  // namespace flexarm::hal
