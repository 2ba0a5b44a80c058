#include "flexarm/can_bridge/monotonic_clock.hpp"

#include <time.h>

namespace flexarm::can_bridge {

std::uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
}

}  // namespace flexarm::can_bridge
