// Counts what a SocketCanPort's kernel filter (CAN_RAW_FILTER) drops, which the kernel
// itself does silently: a second raw socket on the interface with the complement filter
// (every accepted id inverted, CAN_RAW_JOIN_FILTERS: a frame passes only when it matches
// none of them). The program never reads it while it runs (no cost in the cycle); its
// receive queue keeps what fits and the kernel counts the rest as the socket's drops
// (SO_MEMINFO, SK_MEMINFO_DROPS), so count() = frames read from the queue + drops, exact.
// Pass the ids the program itself sends with the accepted ones: the other sockets of the
// host receive them (loopback), but they were never "dropped". Classical frames only
// (an FD frame is not counted); extended-id frames are counted (the port drops them).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "flexarm/can_bridge/socketcan_port.hpp"

namespace flexarm::can_bridge {

class FilterDropCounter {
 public:
  /// Opens the counting socket on `ifname` for the complement of `not_counted`. nullptr
  /// with *error set when the kernel refuses it (no CAN_RAW_JOIN_FILTERS before Linux 4.1,
  /// no SO_MEMINFO before 4.12, qemu-user).
  [[nodiscard]] static std::unique_ptr<FilterDropCounter> open(const char* ifname,
                                                               const std::vector<CanIdFilter>& not_counted,
                                                               std::string* error);
  /// The counter of a program's port: opened when the port filters in the kernel
  /// (nullptr otherwise); when the kernel refuses it, prints
  /// "PROGRAM: warning: ...; frames dropped by the kernel filters are not counted".
  [[nodiscard]] static std::unique_ptr<FilterDropCounter> open_for(bool kernel_filtering, const std::string& ifname,
                                                                   const std::vector<CanIdFilter>& not_counted,
                                                                   const char* program);
  ~FilterDropCounter();
  FilterDropCounter(const FilterDropCounter&) = delete;
  FilterDropCounter& operator=(const FilterDropCounter&) = delete;
  FilterDropCounter(FilterDropCounter&&) = delete;
  FilterDropCounter& operator=(FilterDropCounter&&) = delete;

  /// Frames since open() that matched none of the filters (drains the queue; call it at
  /// the end of a run). nullopt if the socket failed on the way.
  [[nodiscard]] std::optional<std::uint64_t> count();

 private:
  explicit FilterDropCounter(int fd) : fd_(fd) {}
  int fd_ = -1;
  std::uint64_t read_ = 0;
};

}  // namespace flexarm::can_bridge
