// CLOCK_MONOTONIC for the Linux programs (flexarm-ctl, flexarm-plant, the SocketCAN port):
// the one place it is read.
#pragma once

#include <cstdint>

namespace flexarm::can_bridge {

/// CLOCK_MONOTONIC in ns: one clock_gettime (through the vDSO where the kernel has one;
/// a system call in user-mode-linux).
std::uint64_t monotonic_ns();

}  // namespace flexarm::can_bridge
