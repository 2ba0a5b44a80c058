// CAN frame and CAN port interface: the only view of the bus the firmware has.
// Heap-free, OS-free. One CanFrame type covers classical CAN and CAN FD (len <= 64).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace flexarm::hal {

/// Classical CAN / CAN FD frame, 11-bit identifiers (CANopen predefined connection set).
struct CanFrame {
  static constexpr std::size_t kMaxClassicalLen = 8;
  static constexpr std::size_t kMaxFdLen = 64;

  std::uint32_t id = 0;  ///< 11-bit identifier (COB-ID)
  std::uint8_t len = 0;  ///< payload length in bytes (DLC decoded)
  bool fd = false;       ///< CAN FD frame (len may exceed 8)
  bool rtr = false;      ///< remote transmission request
  std::array<std::uint8_t, kMaxFdLen> data{};

  friend bool operator==(const CanFrame&, const CanFrame&) = default;
};

/// Makes f a classical data frame in place: id, len, no FD, no RTR, data bytes 0..7 zero.
/// The CAN FD bytes 8..63 are not touched (not part of a classical frame): the encoders
/// that write into a buffer with it (pdo::encode_into, ...) are used on buffers that hold
/// classical frames only, where those bytes stay zero, so the frame equals the one the
/// value-returning encoder builds. Cheaper than `f = CanFrame{...}` (72 bytes zeroed and
/// copied per frame: docs/cross.md "Instructions per cycle and phase").
inline void set_classical(CanFrame& f, std::uint32_t id, std::uint8_t len) {
  f.id = id;
  f.len = len;
  f.fd = false;
  f.rtr = false;
  for (std::size_t i = 0; i < CanFrame::kMaxClassicalLen; ++i) f.data[i] = 0;
}

/// A received frame with the time it was taken off the bus (port's clock, ns).
struct RxFrame {
  CanFrame frame;
  std::uint64_t t_ns = 0;
};

/// Error state of a CAN controller (ISO 11898-1 fault confinement) or its interface.
enum class CanBusState : std::uint8_t {
  kErrorActive,
  kErrorWarning,
  kErrorPassive,
  kBusOff,
  kInterfaceDown,
};

/// Counters every port keeps; never reset implicitly.
struct CanPortCounters {
  std::uint64_t tx_frames = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t tx_dropped = 0;    ///< send refused (buffer full, interface down)
  std::uint64_t rx_filtered = 0;   ///< frames dropped by the (user-space) filter
  std::uint64_t error_frames = 0;  ///< error frames / controller error reports seen
  /// Frames the receive queue lost (SocketCAN: SO_RXQ_OVFL; memory port: ring full).
  /// A lost frame is a fault for the cycle: it may have been any node's feedback.
  std::uint64_t rx_overflow = 0;
  /// Times the interface was seen going down (ENETDOWN / link flags), even if it is up
  /// again by the next bus_state(): frames sent or received meanwhile are lost.
  std::uint64_t link_down_events = 0;
};

/// The two counters of CanPortCounters that mean lost frames (what the cycle's monitor
/// compares in every poll: fw::CycleMonitor, fw::BasicCycle::poll_inputs).
struct CanLossCounters {
  std::uint64_t rx_overflow = 0;
  std::uint64_t link_down_events = 0;
};

/// The CAN port the firmware talks through. Implementations: in-memory (unit tests),
/// SocketCAN (can_bridge/), the target board's CAN peripheral (later).
/// Non-blocking: send() and receive() never wait.
class CanPort {
 public:
  CanPort() = default;
  CanPort(const CanPort&) = delete;
  CanPort& operator=(const CanPort&) = delete;
  CanPort(CanPort&&) = delete;
  CanPort& operator=(CanPort&&) = delete;
  virtual ~CanPort() = default;

  /// Queue frames for transmission; returns how many were accepted (the rest are
  /// dropped and counted, never queued for later).
  virtual std::size_t send(std::span<const CanFrame> frames) = 0;
  /// Move up to out.size() received frames into out; returns how many.
  virtual std::size_t receive(std::span<RxFrame> out) = 0;
  /// The bus state now. Not const: a port may look at its device to answer (the SocketCAN
  /// port checks the interface at most every 100 ms and refreshes its clock offset).
  [[nodiscard]] virtual CanBusState bus_state() = 0;
  [[nodiscard]] virtual CanPortCounters counters() const = 0;
  /// counters()' rx_overflow and link_down_events. A port overrides it when it can give
  /// the two without building all of its counters (the cycle reads them in every poll).
  [[nodiscard]] virtual CanLossCounters loss_counters() const {
    const CanPortCounters c = counters();
    return {c.rx_overflow, c.link_down_events};
  }
};

}  // namespace flexarm::hal
