// SocketCAN port: raw PF_CAN socket, batched I/O, kernel or user-space filtering.
#include "flexarm/can_bridge/socketcan_port.hpp"

#include "flexarm/can_bridge/monotonic_clock.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if_arp.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <utility>

namespace flexarm::can_bridge {
namespace {

using hal::CanBusState;
using hal::CanFrame;
using hal::RxFrame;

constexpr std::size_t kBatch = 32;                       // frames per sendmmsg / recvmmsg
constexpr int kMaxRecvCallsPerReceive = 16;              // bound the work of one receive()
constexpr std::uint64_t kIfCheckPeriodNs = 100'000'000;  // SIOCGIFFLAGS poll while up
// ... or after this many bus_state() calls without a newer receive stamp (no traffic).
constexpr std::uint32_t kIfCheckCalls = 1000;

std::int64_t ts_to_ns(const timespec& ts) {
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

std::string errno_text(int err) {
  std::string s = std::strerror(err);
  s += " (errno ";
  s += std::to_string(err);
  s += ")";
  return s;
}

bool valid_fd_len(std::uint8_t len) {
  if (len <= 8) return true;
  switch (len) {
    case 12:
    case 16:
    case 20:
    case 24:
    case 32:
    case 48:
    case 64: return true;
    default: return false;
  }
}

bool fill_ifreq(ifreq& ifr, const std::string& name) {
  std::memset(&ifr, 0, sizeof ifr);
  if (name.size() >= sizeof ifr.ifr_name) return false;
  std::memcpy(ifr.ifr_name, name.data(), name.size());
  return true;
}

// Interface flags via SIOCGIFFLAGS on any socket; returns -errno on failure.
int if_flags(int fd, const std::string& name) {
  ifreq ifr{};
  if (!fill_ifreq(ifr, name)) return -ENAMETOOLONG;
  if (::ioctl(fd, SIOCGIFFLAGS, &ifr) < 0) return -errno;
  return ifr.ifr_flags;
}

template <typename T> int set_opt(int fd, int level, int name, const T& value) {
  return ::setsockopt(fd, level, name, &value, static_cast<socklen_t>(sizeof value));
}

}  // namespace

const char* to_string(CanBusState state) noexcept {
  switch (state) {
    case CanBusState::kErrorActive: return "error-active";
    case CanBusState::kErrorWarning: return "error-warning";
    case CanBusState::kErrorPassive: return "error-passive";
    case CanBusState::kBusOff: return "bus-off";
    case CanBusState::kInterfaceDown: return "interface-down";
  }
  return "unknown";
}

SocketCanPort::SocketCanPort(std::string ifname, SocketCanOptions options)
    : ifname_(std::move(ifname)), options_(std::move(options)) {}

SocketCanPort::~SocketCanPort() {
  if (fd_ >= 0) ::close(fd_);
}

SocketCanOpenResult SocketCanPort::open(const char* ifname, const SocketCanOptions& options) {
  SocketCanOpenResult r;
  if (ifname == nullptr || *ifname == '\0') {
    r.error = "SocketCAN: no CAN interface name given (set e.g. FLEXARM_CAN_IF=vcan0)";
    r.error_code = EINVAL;
    return r;
  }
  const std::string name(ifname);
  if (name.size() >= IFNAMSIZ) {
    r.error = "SocketCAN: interface name '" + name + "' is too long (at most " + std::to_string(IFNAMSIZ - 1) +
              " characters)";
    r.error_code = ENAMETOOLONG;
    return r;
  }
  for (const auto& f : options.filters) {
    if ((f.id & ~0x7FFU) != 0 || (f.mask & ~0x7FFU) != 0) {
      r.error = "SocketCAN '" + name + "': filter id/mask outside the 11-bit range";
      r.error_code = EINVAL;
      return r;
    }
  }
  std::unique_ptr<SocketCanPort> port(new SocketCanPort(name, options));
  int err = 0;
  std::string msg = port->setup_socket(&err);
  if (!msg.empty()) {
    r.error = std::move(msg);
    r.error_code = err;
    return r;
  }
  r.port = std::move(port);
  return r;
}

// ---- socket set-up: setup_socket() runs these steps in order; each failing step closes
// the descriptor and returns the message (the error code in *error_code).
std::string SocketCanPort::setup_failed(int* error_code, int err, const std::string& what) {
  *error_code = err;
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  return "cannot open CAN interface '" + ifname_ + "': " + what;
}

std::string SocketCanPort::open_raw_socket(int* error_code) {
  if (fd_ >= 0) {  // re-creating after the interface was deleted and came back
    ::close(fd_);
    fd_ = -1;
  }
  // Blocking descriptor: every call passes MSG_DONTWAIT except fetch()'s wait, which
  // blocks in recvmmsg itself (SO_RCVTIMEO) instead of a separate poll.
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ >= 0) return {};
  const int e = errno;
  switch (e) {
    case EAFNOSUPPORT:
      return setup_failed(error_code, e,
                          "this kernel has no SocketCAN support: socket(PF_CAN) failed with "
                          "EAFNOSUPPORT (address family not supported by protocol). Load the "
                          "'can' and 'can-raw' modules, or run under tools/with-vcan, which "
                          "boots a user-mode-linux guest with vcan");
    case EPROTONOSUPPORT:
      return setup_failed(error_code, e,
                          "raw CAN sockets are not available: socket(PF_CAN, SOCK_RAW, CAN_RAW) "
                          "failed with EPROTONOSUPPORT (load the 'can-raw' module)");
    case EACCES:
    case EPERM:
      return setup_failed(error_code, e, "permission denied creating a PF_CAN socket (" + errno_text(e) + ")");
    default: return setup_failed(error_code, e, "socket(PF_CAN) failed: " + errno_text(e));
  }
}

std::string SocketCanPort::check_can_interface(int* error_code, int* mtu) {
  ifreq ifr{};
  fill_ifreq(ifr, ifname_);
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) {
    const int e = errno;
    if (e == ENODEV) return setup_failed(error_code, e, "no such network interface (ip link show " + ifname_ + ")");
    return setup_failed(error_code, e, "SIOCGIFINDEX failed: " + errno_text(e));
  }
  ifindex_ = ifr.ifr_ifindex;

  fill_ifreq(ifr, ifname_);
  if (::ioctl(fd_, SIOCGIFHWADDR, &ifr) == 0 && ifr.ifr_hwaddr.sa_family != ARPHRD_CAN) {
    return setup_failed(error_code, ENODEV,
                        "not a CAN interface (link type " + std::to_string(ifr.ifr_hwaddr.sa_family) + ", CAN is " +
                            std::to_string(ARPHRD_CAN) + ")");
  }

  *mtu = CAN_MTU;
  fill_ifreq(ifr, ifname_);
  if (::ioctl(fd_, SIOCGIFMTU, &ifr) == 0) *mtu = ifr.ifr_mtu;
  return {};
}

std::string SocketCanPort::apply_filters(int* error_code) {
  // Filters: kernel if possible, else user space (qemu-user: ENOPROTOOPT).
  kernel_filtering_ = false;
  if (options_.filters.empty() || !options_.kernel_filter) return {};
  std::vector<can_filter> kf;
  kf.reserve(options_.filters.size());
  for (const auto& f : options_.filters) {
    // EFF flag in the mask: extended frames never match an 11-bit filter.
    kf.push_back(can_filter{f.id, f.mask | CAN_EFF_FLAG});
  }
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, kf.data(),
                   static_cast<socklen_t>(kf.size() * sizeof(can_filter))) == 0) {
    kernel_filtering_ = true;
  } else if (errno == ENOPROTOOPT) {
    notes_ += "CAN_RAW_FILTER refused (ENOPROTOOPT, e.g. qemu-user): filtering in user space; ";
  } else {
    return setup_failed(error_code, errno, "setting CAN_RAW_FILTER failed: " + errno_text(errno));
  }
  return {};
}

void SocketCanPort::apply_raw_options(int mtu) {
  if (options_.error_frames) {
    const can_err_mask_t mask = CAN_ERR_MASK;
    if (set_opt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, mask) != 0) {
      notes_ += "CAN_RAW_ERR_FILTER refused (" + errno_text(errno) + "): no error frames; ";
    }
  }
  const int own = options_.receive_own ? 1 : 0;
  if (set_opt(fd_, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, own) != 0 && options_.receive_own) {
    notes_ += "CAN_RAW_RECV_OWN_MSGS refused (" + errno_text(errno) + "); ";
  }
  fd_enabled_ = false;
  if (!options_.want_fd) return;
  if (mtu != CANFD_MTU) {
    notes_ += "interface MTU " + std::to_string(mtu) + " is not CAN FD (72): classical CAN only; ";
    return;
  }
  const int on = 1;
  if (set_opt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, on) == 0) {
    fd_enabled_ = true;
  } else {
    notes_ += "CAN_RAW_FD_FRAMES refused (" + errno_text(errno) + "): classical CAN only; ";
  }
}

void SocketCanPort::apply_socket_options() {
  // Small send buffer: the kernel clamps 0 to its minimum (SOCK_MIN_SNDBUF).
  const int v = std::max(options_.sndbuf_bytes, 0);
  if (set_opt(fd_, SOL_SOCKET, SO_SNDBUF, v) != 0) {
    notes_ += "SO_SNDBUF refused (" + errno_text(errno) + "); ";
  }
  int eff = 0;
  socklen_t len = sizeof eff;
  if (::getsockopt(fd_, SOL_SOCKET, SO_SNDBUF, &eff, &len) == 0) sndbuf_bytes_ = eff;
  if (options_.rcvbuf_bytes > 0 && set_opt(fd_, SOL_SOCKET, SO_RCVBUF, options_.rcvbuf_bytes) != 0) {
    notes_ += "SO_RCVBUF refused (" + errno_text(errno) + "); ";
  }

  ts_source_ = RxTimestampSource::kUserSpace;
  const int on = 1;
  if (options_.kernel_timestamps) {
    if (set_opt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, on) == 0) {
      ts_source_ = RxTimestampSource::kKernel;
    } else {
      notes_ += "SO_TIMESTAMPNS refused (" + errno_text(errno) + "): user-space timestamps; ";
    }
  }
  (void)set_opt(fd_, SOL_SOCKET, SO_RXQ_OVFL, on);  // optional: kernel drop counter
  have_ovfl_raw_ = false;
}

std::string SocketCanPort::bind_socket(int* error_code) {
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex_;
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    if (e == ENODEV) return setup_failed(error_code, e, "bind failed: not a CAN interface or it disappeared (ENODEV)");
    return setup_failed(error_code, e, "bind failed: " + errno_text(e));
  }
  return {};
}

std::string SocketCanPort::setup_socket(int* error_code) {
  notes_.clear();
  int mtu = CAN_MTU;
  std::string msg = open_raw_socket(error_code);
  if (msg.empty()) msg = check_can_interface(error_code, &mtu);
  if (msg.empty()) msg = apply_filters(error_code);
  if (!msg.empty()) return msg;
  apply_raw_options(mtu);
  apply_socket_options();
  msg = bind_socket(error_code);
  if (!msg.empty()) return msg;

  const int flags = if_flags(fd_, ifname_);
  state_ = (flags >= 0 && (flags & IFF_UP) == 0) ? CanBusState::kInterfaceDown : CanBusState::kErrorActive;
  controller_state_ = CanBusState::kErrorActive;
  need_reopen_ = false;
  rcvtimeo_ns_ = 0;
  refresh_clock_offset();
  return {};
}

void SocketCanPort::refresh_clock_offset() {
  timespec mono{};
  timespec real{};
  clock_gettime(CLOCK_MONOTONIC, &mono);
  clock_gettime(CLOCK_REALTIME, &real);
  kernel_calls_ += 2;
  real_to_mono_ns_ = ts_to_ns(mono) - ts_to_ns(real);
  newest_rx_ns_ = std::max<std::uint64_t>(newest_rx_ns_, static_cast<std::uint64_t>(ts_to_ns(mono)));
}

bool SocketCanPort::accepted(std::uint32_t id) const {
  if (options_.filters.empty()) return true;
  return std::any_of(options_.filters.begin(), options_.filters.end(),
                     [id](const CanIdFilter& f) { return (id & f.mask) == (f.id & f.mask); });
}

void SocketCanPort::note_os_error(int err, const char* what) {
  last_error_ = std::string(what) + " on '" + ifname_ + "': " + errno_text(err);
  if (err == ENETDOWN || err == ENODEV || err == ENXIO) {
    mark_down();
    if (err != ENETDOWN) need_reopen_ = true;  // unregistered: binding is gone
  }
}

void SocketCanPort::try_recover() {
  if (fd_ < 0) return;
  const int flags = if_flags(fd_, ifname_);
  ++kernel_calls_;
  if (flags < 0) {
    if (-flags == ENODEV) need_reopen_ = true;
    return;
  }
  if ((flags & IFF_UP) == 0) {
    mark_down();
    return;
  }
  if (need_reopen_) return;  // up again, but send()/receive() must re-create the socket
  if (state_ == CanBusState::kInterfaceDown) {
    controller_state_ = CanBusState::kErrorActive;  // down/up restarts the controller
    state_ = controller_state_;
  }
}

CanBusState SocketCanPort::bus_state() {
  // No clock read per call: time is the newest receive stamp; without traffic, a call
  // count bounds the interval. Each check also refreshes the REALTIME -> MONOTONIC offset.
  ++calls_since_check_;
  if (state_ == CanBusState::kInterfaceDown || newest_rx_ns_ - last_if_check_ns_ >= kIfCheckPeriodNs ||
      calls_since_check_ >= kIfCheckCalls) {
    calls_since_check_ = 0;
    refresh_clock_offset();
    last_if_check_ns_ = newest_rx_ns_;
    try_recover();
  }
  return state_;
}

void SocketCanPort::mark_down() {
  if (state_ != CanBusState::kInterfaceDown) ++link_down_events_;
  state_ = CanBusState::kInterfaceDown;
}

hal::CanPortCounters SocketCanPort::counters() const {
  hal::CanPortCounters c = counters_;
  c.rx_overflow = rx_overflow_;
  c.link_down_events = link_down_events_;
  return c;
}

bool SocketCanPort::wait_readable(int timeout_ms) {
  if (fd_ < 0) return false;
  pollfd p{fd_, POLLIN, 0};
  ++kernel_calls_;
  return ::poll(&p, 1, timeout_ms) > 0 && (p.revents & (POLLIN | POLLERR)) != 0;
}

void SocketCanPort::handle_error_frame(std::uint32_t can_id, const std::uint8_t* d, std::uint8_t len) {
  ++counters_.error_frames;
  CanBusState s = controller_state_;
  if ((can_id & CAN_ERR_RESTARTED) != 0) s = CanBusState::kErrorActive;
  if ((can_id & CAN_ERR_CRTL) != 0 && len > 1) {
    const std::uint8_t c = d[1];
    if ((c & CAN_ERR_CRTL_ACTIVE) != 0) s = CanBusState::kErrorActive;
    if ((c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) s = CanBusState::kErrorWarning;
    if ((c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) s = CanBusState::kErrorPassive;
  } else if ((can_id & CAN_ERR_CNT) != 0 && len > 7) {
    const unsigned worst = std::max<unsigned>(d[6], d[7]);
    s = worst >= 128 ? CanBusState::kErrorPassive
                     : (worst >= 96 ? CanBusState::kErrorWarning : CanBusState::kErrorActive);
  }
  if ((can_id & CAN_ERR_BUSOFF) != 0) s = CanBusState::kBusOff;
  controller_state_ = s;
  if (state_ != CanBusState::kInterfaceDown) state_ = s;
}

std::size_t SocketCanPort::send(std::span<const CanFrame> frames) {
  if (need_reopen_) {
    int err = 0;
    if (::if_nametoindex(ifname_.c_str()) != 0) (void)setup_socket(&err);
  }
  if (state_ == CanBusState::kInterfaceDown) try_recover();
  if (state_ == CanBusState::kInterfaceDown || fd_ < 0) {
    counters_.tx_dropped += frames.size();
    return 0;
  }

  std::array<canfd_frame, kBatch> buf{};
  std::array<iovec, kBatch> iov{};
  std::array<mmsghdr, kBatch> msgs{};
  std::size_t accepted = 0;
  std::size_t i = 0;
  bool stop = false;
  while (i < frames.size() && !stop) {
    std::size_t n = 0;
    for (; i < frames.size() && n < kBatch; ++i) {
      const CanFrame& f = frames[i];
      const bool ok =
          f.id <= CAN_SFF_MASK && (f.fd ? (fd_enabled_ && !f.rtr && f.len <= CanFrame::kMaxFdLen && valid_fd_len(f.len))
                                        : f.len <= CanFrame::kMaxClassicalLen);
      if (!ok) {
        ++counters_.tx_dropped;
        continue;
      }
      canfd_frame& c = buf[n];
      c = canfd_frame{};
      c.can_id = f.id | (f.rtr ? CAN_RTR_FLAG : 0U);
      c.len = f.len;
      if (f.fd) c.flags = CANFD_BRS;
      if (!f.rtr) std::memcpy(c.data, f.data.data(), f.len);
      iov[n].iov_base = &c;
      iov[n].iov_len = f.fd ? CANFD_MTU : CAN_MTU;
      msgs[n] = mmsghdr{};
      msgs[n].msg_hdr.msg_iov = &iov[n];
      msgs[n].msg_hdr.msg_iovlen = 1;
      ++n;
    }
    std::size_t done = 0;
    while (done < n) {
      const int r = ::sendmmsg(fd_, msgs.data() + done, static_cast<unsigned>(n - done), MSG_DONTWAIT);
      ++kernel_calls_;
      if (r > 0) {
        done += static_cast<std::size_t>(r);
        continue;
      }
      const int e = errno;
      if (r < 0 && e == EINTR) continue;
      if (r < 0) note_os_error(e, "send");
      stop = true;  // buffer full (EAGAIN/ENOBUFS) or interface gone: drop the rest
      break;
    }
    accepted += done;
    counters_.tx_dropped += n - done;
  }
  // Frames never looked at because we stopped early are dropped too (never queued).
  if (i < frames.size()) counters_.tx_dropped += frames.size() - i;
  counters_.tx_frames += accepted;
  return accepted;
}

int SocketCanPort::recv_batch(std::span<RxFrame> out, std::size_t* stored, int flags) {
  // Storage for one recvmmsg call.
  struct Slot {
    canfd_frame frame;
    alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t)) + 64> ctrl;
  };
  std::array<Slot, kBatch> slots;
  std::array<iovec, kBatch> iov{};
  std::array<mmsghdr, kBatch> msgs{};
  const std::size_t want = std::min(out.size(), kBatch);
  for (std::size_t k = 0; k < want; ++k) {
    iov[k].iov_base = &slots[k].frame;
    iov[k].iov_len = sizeof(canfd_frame);
    msgs[k] = mmsghdr{};
    msgs[k].msg_hdr.msg_iov = &iov[k];
    msgs[k].msg_hdr.msg_iovlen = 1;
    msgs[k].msg_hdr.msg_control = slots[k].ctrl.data();
    msgs[k].msg_hdr.msg_controllen = slots[k].ctrl.size();
  }
  const bool blocking = (flags & MSG_WAITFORONE) != 0;
  int r = -1;
  do {
    r = ::recvmmsg(fd_, msgs.data(), static_cast<unsigned>(want), flags, nullptr);
    ++kernel_calls_;
  } while (r < 0 && errno == EINTR && !blocking);  // a signal ends a wait (the caller looks)
  if (r < 0) {
    const int e = errno;
    if (e != EAGAIN && e != EWOULDBLOCK && e != EINTR) note_os_error(e, "receive");
    return -1;  // nothing more now
  }

  // Kernel stamps are CLOCK_REALTIME: mapped onto CLOCK_MONOTONIC with the offset read at
  // open and at every interface check (bus_state()), so a batch costs no clock read.
  // Without kernel stamps: CLOCK_MONOTONIC read once after the call.
  const std::int64_t offset = real_to_mono_ns_;
  std::int64_t mono_now = static_cast<std::int64_t>(newest_rx_ns_);
  if (ts_source_ == RxTimestampSource::kUserSpace) {
    mono_now = static_cast<std::int64_t>(monotonic_ns());
    ++kernel_calls_;
  }

  std::size_t n = 0;
  for (int k = 0; k < r; ++k) {
    const msghdr& h = msgs[static_cast<std::size_t>(k)].msg_hdr;
    const canfd_frame& c = slots[static_cast<std::size_t>(k)].frame;
    const unsigned bytes = msgs[static_cast<std::size_t>(k)].msg_len;
    std::int64_t t = mono_now;
    for (cmsghdr* cm = CMSG_FIRSTHDR(&h); cm != nullptr; cm = CMSG_NXTHDR(const_cast<msghdr*>(&h), cm)) {
      if (cm->cmsg_level != SOL_SOCKET) continue;
      if (cm->cmsg_type == SCM_TIMESTAMPNS && cm->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(cm), sizeof ts);
        if (ts.tv_sec != 0 || ts.tv_nsec != 0) t = ts_to_ns(ts) + offset;
      } else if (cm->cmsg_type == SO_RXQ_OVFL && cm->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
        std::uint32_t drops = 0;
        std::memcpy(&drops, CMSG_DATA(cm), sizeof drops);
        if (have_ovfl_raw_)
          rx_overflow_ += drops - last_ovfl_raw_;  // wraps correctly
        else
          rx_overflow_ += drops;
        last_ovfl_raw_ = drops;
        have_ovfl_raw_ = true;
      }
    }
    if (bytes != CAN_MTU && bytes != CANFD_MTU) continue;  // not a CAN frame we know
    if ((c.can_id & CAN_ERR_FLAG) != 0) {
      handle_error_frame(c.can_id, c.data, std::min<std::uint8_t>(c.len, 8));
      continue;
    }
    if ((c.can_id & CAN_EFF_FLAG) != 0) {
      ++rx_extended_;
      ++counters_.rx_filtered;
      continue;
    }
    const std::uint32_t id = c.can_id & CAN_SFF_MASK;
    if (!kernel_filtering_ && !accepted(id)) {
      ++counters_.rx_filtered;
      continue;
    }
    RxFrame& o = out[n++];
    o.frame = CanFrame{};
    o.frame.id = id;
    o.frame.fd = bytes == CANFD_MTU;
    o.frame.rtr = !o.frame.fd && (c.can_id & CAN_RTR_FLAG) != 0;
    const std::uint8_t max_len = o.frame.fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN;
    o.frame.len = std::min(c.len, max_len);
    if (!o.frame.rtr) std::memcpy(o.frame.data.data(), c.data, o.frame.len);
    o.t_ns = static_cast<std::uint64_t>(t);
    newest_rx_ns_ = std::max(newest_rx_ns_, o.t_ns);
    ++counters_.rx_frames;
  }
  *stored = n;
  return r;
}

std::size_t SocketCanPort::receive(std::span<RxFrame> out) {
  if (need_reopen_) {
    int err = 0;
    if (::if_nametoindex(ifname_.c_str()) != 0) (void)setup_socket(&err);
  }
  // While down, still read: that consumes the socket's pending ENETDOWN and any frames
  // queued before the interface went down.
  if (state_ == CanBusState::kInterfaceDown) try_recover();
  if (fd_ < 0) return 0;
  std::size_t got = 0;
  // Frames fetch() took in first; when its batch was short the queue was drained then,
  // and no further call is made until the next fetch().
  while (pending_pos_ < pending_n_ && got < out.size()) out[got++] = pending_[pending_pos_++];
  if (got == out.size() || (fetch_mode_ && fetch_drained_)) return got;
  for (int call = 0; call < kMaxRecvCallsPerReceive && got < out.size(); ++call) {
    const std::size_t want = std::min(out.size() - got, kBatch);
    std::size_t stored = 0;
    const int r = recv_batch(out.subspan(got), &stored, MSG_DONTWAIT);
    got += stored;
    if (r < 0 || static_cast<std::size_t>(r) < want) {  // queue drained
      fetch_drained_ = true;
      break;
    }
  }
  return got;
}

std::size_t SocketCanPort::fetch(std::uint64_t timeout_ns) {
  fetch_mode_ = true;
  if (pending_pos_ < pending_n_) return pending_n_ - pending_pos_;  // not yet taken
  pending_pos_ = pending_n_ = 0;
  if (need_reopen_) {
    int err = 0;
    if (::if_nametoindex(ifname_.c_str()) != 0) (void)setup_socket(&err);
  }
  if (state_ == CanBusState::kInterfaceDown) try_recover();
  if (fd_ < 0) return 0;
  int flags = MSG_DONTWAIT;
  if (timeout_ns > 0) {
    if (timeout_ns != rcvtimeo_ns_) {
      timeval tv{static_cast<time_t>(timeout_ns / 1'000'000'000ULL),
                 static_cast<suseconds_t>((timeout_ns % 1'000'000'000ULL + 999) / 1000)};
      ++kernel_calls_;
      if (set_opt(fd_, SOL_SOCKET, SO_RCVTIMEO, tv) == 0) rcvtimeo_ns_ = timeout_ns;
    }
    if (rcvtimeo_ns_ == timeout_ns) {
      flags = MSG_WAITFORONE;
    } else {  // SO_RCVTIMEO refused: wait with poll, then take in without waiting
      (void)wait_readable(static_cast<int>(std::max<std::uint64_t>(1, timeout_ns / 1'000'000ULL)));
    }
  }
  std::size_t stored = 0;
  const int r = recv_batch(pending_, &stored, flags);
  fetch_drained_ = r < static_cast<int>(kBatch);
  pending_n_ = stored;
  return stored;
}

}  // namespace flexarm::can_bridge
