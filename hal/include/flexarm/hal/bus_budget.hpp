// Worst-case bus load of one control cycle (docs/can-protocol.md "Bus budget").
// Frame length: can-utils canframelen.c worst case for classical 11-bit frames,
// 55 + 10 n bits (stuff bits and 3-bit interframe space included); 47 + 8 n without
// stuffing (the "no stuffing" lower bound).
#pragma once

#include <cstdint>

#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/pdo.hpp"

namespace flexarm::hal::budget {

inline constexpr std::uint32_t kBitrate_bit_s = 1000000;  ///< 1 Mbit/s
inline constexpr double kMaxCyclicLoad = 0.80;            ///< design limit (tested)

constexpr std::uint32_t worst_bits(std::uint32_t data_bytes) { return 55 + 10 * data_bytes; }
constexpr std::uint32_t best_bits(std::uint32_t data_bytes) { return 47 + 8 * data_bytes; }

/// Frames on the bus in every 1 kHz cycle.
struct CyclicFrame {
  const char* what;
  std::uint32_t count;
  std::uint32_t dlc;
};
inline constexpr std::uint32_t kSyncDlc = 1;  ///< SYNC with counter (0x1019 != 0)
inline constexpr CyclicFrame kCyclic[] = {
    {"SYNC 0x080", 1, kSyncDlc},
    {"drive RPDO1 target torque 0x201-0x203", 3, pdo::kDriveRpdo1.dlc},
    {"drive TPDO1 feedback 0x181-0x183", 3, pdo::kDriveTpdo1.dlc},
    {"gauge TPDO1 deflection 0x184", 1, pdo::kGaugeTpdo1.dlc},
};

constexpr std::uint32_t cyclic_worst_bits() {
  std::uint32_t b = 0;
  for (const auto& f : kCyclic) b += f.count * worst_bits(f.dlc);
  return b;
}
constexpr std::uint32_t cyclic_best_bits() {
  std::uint32_t b = 0;
  for (const auto& f : kCyclic) b += f.count * best_bits(f.dlc);
  return b;
}
constexpr std::uint32_t bits_per_cycle() { return kBitrate_bit_s / (1000000 / canopen::kCyclePeriod_us); }

/// Sporadic traffic, as average bits per cycle at its maximum rate:
/// heartbeats of 5 producers (3 drives, gauge, master) every 0x1017 ms; the three
/// statusword TPDO2s at their event timer (steady state) or, in the worst case, at their
/// inhibit time; controlword RPDO2 at the master's retry period.
constexpr double heartbeat_bits_per_cycle() {
  return 5.0 * worst_bits(1) * canopen::kCyclePeriod_us / (canopen::kHeartbeatProducer_ms * 1000.0);
}
constexpr double status_worst_bits_per_cycle() {
  return 3.0 * worst_bits(pdo::kDriveTpdo2.dlc) * canopen::kCyclePeriod_us / (canopen::kStatusInhibit_100us * 100.0);
}

}  // namespace flexarm::hal::budget
