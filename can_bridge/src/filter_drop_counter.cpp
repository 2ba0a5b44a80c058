// See filter_drop_counter.hpp.
#include "flexarm/can_bridge/filter_drop_counter.hpp"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <linux/sock_diag.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace flexarm::can_bridge {

std::unique_ptr<FilterDropCounter> FilterDropCounter::open(const char* ifname,
                                                           const std::vector<CanIdFilter>& not_counted,
                                                           std::string* error) {
  auto fail = [&](const char* what, int fd) -> std::unique_ptr<FilterDropCounter> {
    if (error != nullptr)
      *error = std::string("filter drop counter on '") + ifname + "': " + what + ": " + std::strerror(errno);
    if (fd >= 0) ::close(fd);
    return nullptr;
  };
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) return fail("socket", fd);
  std::vector<can_filter> inv;
  inv.reserve(not_counted.size());
  // The port's filters carry CAN_EFF_FLAG in the mask (extended frames never match), so
  // extended frames match every inverted one: counted, as the port drops them.
  for (const auto& f : not_counted) inv.push_back(can_filter{f.id | CAN_INV_FILTER, f.mask | CAN_EFF_FLAG});
  const int join = 1;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_JOIN_FILTERS, &join, sizeof join) != 0)
    return fail("CAN_RAW_JOIN_FILTERS", fd);
  if (!inv.empty() && ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, inv.data(),
                                   static_cast<socklen_t>(inv.size() * sizeof(can_filter))) != 0) {
    return fail("CAN_RAW_FILTER", fd);
  }
  std::array<std::uint32_t, SK_MEMINFO_VARS> mem{};
  socklen_t len = sizeof mem;
  if (::getsockopt(fd, SOL_SOCKET, SO_MEMINFO, mem.data(), &len) != 0) return fail("SO_MEMINFO", fd);
  const unsigned idx = ::if_nametoindex(ifname);
  if (idx == 0) return fail("if_nametoindex", fd);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(idx);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) return fail("bind", fd);
  return std::unique_ptr<FilterDropCounter>(new FilterDropCounter(fd));
}

std::unique_ptr<FilterDropCounter> FilterDropCounter::open_for(bool kernel_filtering, const std::string& ifname,
                                                               const std::vector<CanIdFilter>& not_counted,
                                                               const char* program) {
  if (!kernel_filtering) return nullptr;
  std::string error;
  auto counter = open(ifname.c_str(), not_counted, &error);
  if (!counter) {
    std::fprintf(stderr, "%s: warning: %s; frames dropped by the kernel filters are not counted\n", program,
                 error.c_str());
  }
  return counter;
}

FilterDropCounter::~FilterDropCounter() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<std::uint64_t> FilterDropCounter::count() {
  if (fd_ < 0) return std::nullopt;
  can_frame f{};
  for (;;) {
    const ssize_t n = ::recv(fd_, &f, sizeof f, MSG_DONTWAIT);
    if (n > 0) {
      ++read_;
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    break;  // EAGAIN: drained (ENETDOWN etc.: what was read so far, plus the drops)
  }
  std::array<std::uint32_t, SK_MEMINFO_VARS> mem{};
  socklen_t len = sizeof mem;
  if (::getsockopt(fd_, SOL_SOCKET, SO_MEMINFO, mem.data(), &len) != 0) return std::nullopt;
  return read_ + mem[SK_MEMINFO_DROPS];
}

}  // namespace flexarm::can_bridge
