// SocketCAN implementation of flexarm::hal::CanPort (Linux only).
//
// One non-blocking raw PF_CAN socket bound to one interface. Frames go out and come in
// in batches (sendmmsg / recvmmsg). See docs/vcan.md for how it is tested on vcan.
//
// Construction never throws: SocketCanPort::open() returns either a port or an error
// message that names the interface and says what failed.
#pragma once

#include <cstddef>
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "flexarm/hal/can.hpp"

namespace flexarm::can_bridge {

/// Accept frames whose (11-bit) id satisfies (frame.id & mask) == (id & mask).
struct CanIdFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0x7FF;
};

/// Where RxFrame::t_ns comes from.
enum class RxTimestampSource : std::uint8_t {
  kKernel,     ///< SO_TIMESTAMPNS (kernel receive time), mapped onto CLOCK_MONOTONIC
  kUserSpace,  ///< CLOCK_MONOTONIC read after recvmmsg (kernel stamps unavailable)
};

struct SocketCanOptions {
  /// Frames to accept. Empty: accept every 11-bit data/RTR frame.
  std::vector<CanIdFilter> filters;
  /// Install `filters` in the kernel (CAN_RAW_FILTER). When false, or when the kernel
  /// (or qemu-user) refuses the option with ENOPROTOOPT, filtering happens in user space
  /// and every dropped frame is counted in CanPortCounters::rx_filtered.
  bool kernel_filter = true;
  /// Ask for CAN FD (CAN_RAW_FD_FRAMES). Falls back to classical CAN when the socket
  /// option is refused or the interface MTU is not CANFD_MTU; see fd_enabled().
  bool want_fd = false;
  /// Subscribe to error frames (CAN_RAW_ERR_FILTER = CAN_ERR_MASK); they update
  /// bus_state() and CanPortCounters::error_frames, and are not returned by receive().
  bool error_frames = true;
  /// Receive the frames this socket sent (CAN_RAW_RECV_OWN_MSGS). Off by default.
  bool receive_own = false;
  /// SO_SNDBUF request in bytes; 0 = the kernel minimum (a handful of frames), so that a
  /// stalled bus drops new commands instead of flushing stale ones later.
  int sndbuf_bytes = 0;
  /// SO_RCVBUF request in bytes; 0 = the system default.
  int rcvbuf_bytes = 0;
  /// Request kernel receive timestamps (SO_TIMESTAMPNS).
  bool kernel_timestamps = true;
};

class SocketCanPort;

/// Result of SocketCanPort::open(): a port, or an error message (and errno).
struct SocketCanOpenResult {
  std::unique_ptr<SocketCanPort> port;
  std::string error;   ///< empty on success; otherwise names the interface
  int error_code = 0;  ///< errno of the failing call, 0 if not an OS error
  [[nodiscard]] explicit operator bool() const noexcept { return port != nullptr; }
};

class SocketCanPort final : public hal::CanPort {
 public:
  /// Open `ifname` (e.g. "vcan0", "can0"). Never throws on OS errors.
  [[nodiscard]] static SocketCanOpenResult open(const char* ifname, const SocketCanOptions& options = {});

  ~SocketCanPort() override;

  std::size_t send(std::span<const hal::CanFrame> frames) override;
  std::size_t receive(std::span<hal::RxFrame> out) override;
  [[nodiscard]] hal::CanBusState bus_state() override;
  [[nodiscard]] hal::CanPortCounters counters() const override;

  /// Block until a frame (or an error) is readable, at most timeout_ms (-1: forever).
  /// Returns true when readable. For test harnesses and host tools; firmware loops poll.
  bool wait_readable(int timeout_ms);
  /// Takes in one batch (up to 32 frames) with one recvmmsg: timeout_ns = 0 does not
  /// wait; otherwise the call blocks until the first frame or the timeout (SO_RCVTIMEO,
  /// which the kernel rounds up to whole jiffies, so use it for coarse waits) and then
  /// takes what is queued (MSG_WAITFORONE): waiting and receiving in one system call.
  /// receive() returns these frames first. Once fetch() was used, receive() makes a
  /// system call only to continue a full batch: new frames come in through fetch().
  /// Returns the frames taken in (0 on timeout or signal).
  std::size_t fetch(std::uint64_t timeout_ns);
  /// System calls this port made so far (sendmmsg, recvmmsg, ioctl, poll, setsockopt,
  /// and clock reads, which are system calls where there is no vDSO, e.g. UML). The
  /// 1 kHz path's budget is counted with it (docs/hil.md "System-call budget").
  [[nodiscard]] std::uint64_t kernel_calls() const noexcept { return kernel_calls_; }
  /// Newest receive stamp (CLOCK_MONOTONIC, ns) or, before any frame, the last clock
  /// read: a lower bound of the current time that costs no clock read.
  [[nodiscard]] std::uint64_t newest_rx_ns() const noexcept { return newest_rx_ns_; }
  /// CLOCK_MONOTONIC - CLOCK_REALTIME as last read (open, every interface check).
  [[nodiscard]] std::int64_t realtime_to_monotonic_ns() const noexcept { return real_to_mono_ns_; }

  [[nodiscard]] const std::string& ifname() const noexcept { return ifname_; }
  [[nodiscard]] int native_handle() const noexcept { return fd_; }
  [[nodiscard]] bool fd_enabled() const noexcept { return fd_enabled_; }
  [[nodiscard]] bool kernel_filtering() const noexcept { return kernel_filtering_; }
  [[nodiscard]] RxTimestampSource timestamp_source() const noexcept { return ts_source_; }
  /// Effective SO_SNDBUF as reported by the kernel (bytes).
  [[nodiscard]] int sndbuf_bytes() const noexcept { return sndbuf_bytes_; }
  /// Frames the kernel dropped because our receive queue was full (SO_RXQ_OVFL).
  [[nodiscard]] std::uint64_t rx_overflow() const noexcept { return rx_overflow_; }
  /// Extended-id frames seen (also counted in rx_filtered: CanFrame is 11-bit only).
  [[nodiscard]] std::uint64_t rx_extended() const noexcept { return rx_extended_; }
  /// Human-readable notes about fallbacks taken at open() (ENOPROTOOPT etc.); may be empty.
  [[nodiscard]] const std::string& open_notes() const noexcept { return notes_; }
  /// The last OS error seen by send()/receive() as text (empty if none).
  [[nodiscard]] const std::string& last_error() const noexcept { return last_error_; }

  SocketCanPort(const SocketCanPort&) = delete;
  SocketCanPort& operator=(const SocketCanPort&) = delete;
  SocketCanPort(SocketCanPort&&) = delete;
  SocketCanPort& operator=(SocketCanPort&&) = delete;

 private:
  SocketCanPort(std::string ifname, SocketCanOptions options);

  /// Create, configure and bind the socket. Returns "" or an error message.
  std::string setup_socket(int* error_code);
  // setup_socket's steps (socketcan_port.cpp); a failing one closes fd_ and returns the message.
  std::string setup_failed(int* error_code, int err, const std::string& what);
  std::string open_raw_socket(int* error_code);
  std::string check_can_interface(int* error_code, int* mtu);
  std::string apply_filters(int* error_code);
  void apply_raw_options(int mtu);
  void apply_socket_options();
  std::string bind_socket(int* error_code);
  bool accepted(std::uint32_t id) const;
  void note_os_error(int err, const char* what);
  /// State interface-down; counts the transition (CanPortCounters::link_down_events).
  void mark_down();
  void handle_error_frame(std::uint32_t can_id, const std::uint8_t* data, std::uint8_t len);
  /// While the interface is down: look at IFF_UP, re-create the socket if needed.
  void try_recover();
  /// One recvmmsg: returns messages read (-1: none / error), *stored = frames put in out.
  int recv_batch(std::span<hal::RxFrame> out, std::size_t* stored, int flags);
  /// Reads CLOCK_MONOTONIC and CLOCK_REALTIME once: the kernel stamps' offset.
  void refresh_clock_offset();

  std::string ifname_;
  SocketCanOptions options_;
  int fd_ = -1;
  int ifindex_ = 0;
  bool fd_enabled_ = false;
  bool kernel_filtering_ = false;
  RxTimestampSource ts_source_ = RxTimestampSource::kUserSpace;
  int sndbuf_bytes_ = 0;
  std::string notes_;

  hal::CanBusState state_ = hal::CanBusState::kErrorActive;
  hal::CanBusState controller_state_ = hal::CanBusState::kErrorActive;
  std::string last_error_;
  bool need_reopen_ = false;
  std::uint64_t last_if_check_ns_ = 0;
  hal::CanPortCounters counters_{};
  std::uint64_t rx_overflow_ = 0;
  std::uint64_t link_down_events_ = 0;
  std::uint32_t last_ovfl_raw_ = 0;
  bool have_ovfl_raw_ = false;
  std::uint64_t rx_extended_ = 0;
  std::uint64_t kernel_calls_ = 0;
  std::int64_t real_to_mono_ns_ = 0;
  std::uint64_t newest_rx_ns_ = 0;
  std::uint32_t calls_since_check_ = 0;
  std::uint64_t rcvtimeo_ns_ = 0;           ///< SO_RCVTIMEO as set (0: none)
  std::array<hal::RxFrame, 32> pending_{};  ///< fetch()'s batch
  std::size_t pending_pos_ = 0, pending_n_ = 0;
  bool fetch_mode_ = false, fetch_drained_ = false;
};

/// Text for a bus state ("error-active", "bus-off", "interface-down", ...).
const char* to_string(hal::CanBusState state) noexcept;

}  // namespace flexarm::can_bridge
