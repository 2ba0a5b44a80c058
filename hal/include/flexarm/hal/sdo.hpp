// SDO expedited transfers (CiA 301 7.2.4.3): frame codec, abort codes and the master's
// client with a timeout on the injected time (the server, slave side, is
// flexarm/canopen_slave/sdo_server.hpp). Segmented and block
// transfers are not used on this bus (every object is <= 4 bytes): both sides abort
// them with 0x05040001.
#pragma once

#include <cstdint>
#include <optional>

#include "flexarm/hal/can.hpp"
#include "flexarm/hal/canopen.hpp"

namespace flexarm::hal::sdo {

/// CiA 301 Table 22 abort codes used here.
namespace abort_code {
inline constexpr std::uint32_t kToggleBit = 0x05030000;
inline constexpr std::uint32_t kTimeout = 0x05040000;
inline constexpr std::uint32_t kCommandSpecifier = 0x05040001;
inline constexpr std::uint32_t kUnsupportedAccess = 0x06010000;
inline constexpr std::uint32_t kWriteOnly = 0x06010001;  ///< read of a write-only object
inline constexpr std::uint32_t kReadOnly = 0x06010002;   ///< write of a read-only object
inline constexpr std::uint32_t kNoObject = 0x06020000;
inline constexpr std::uint32_t kLengthMismatch = 0x06070010;
inline constexpr std::uint32_t kLengthTooHigh = 0x06070012;
inline constexpr std::uint32_t kLengthTooLow = 0x06070013;
inline constexpr std::uint32_t kNoSubindex = 0x06090011;
inline constexpr std::uint32_t kInvalidValue = 0x06090030;
inline constexpr std::uint32_t kValueTooHigh = 0x06090031;
inline constexpr std::uint32_t kValueTooLow = 0x06090032;
inline constexpr std::uint32_t kGeneral = 0x08000000;
inline constexpr std::uint32_t kDeviceState = 0x08000022;
}  // namespace abort_code

enum class Kind : std::uint8_t {
  kDownloadRequest,   ///< client -> server, ccs 1 (expedited)
  kDownloadResponse,  ///< server -> client, scs 3
  kUploadRequest,     ///< client -> server, ccs 2
  kUploadResponse,    ///< server -> client, scs 2 (expedited)
  kAbort,             ///< either way, cs 4
};

/// One SDO frame's content (always DLC 8 on the wire).
struct Message {
  Kind kind = Kind::kUploadRequest;
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint8_t size = 0;   ///< 1..4 data bytes, 0 = size not indicated (expedited)
  std::uint32_t data = 0;  ///< little-endian value bits / abort code
  friend bool operator==(const Message&, const Message&) = default;
};

/// to_server: COB-ID 0x600 + node (request) else 0x580 + node (response).
CanFrame encode(canopen::NodeId node, bool to_server, const Message& m);
/// Decodes an SDO frame on 0x600+node (to_server) or 0x580+node. Non-expedited
/// initiate, segment and block command specifiers give kOutOfRange.
canopen::DecodeStatus decode(const CanFrame& f, canopen::NodeId node, bool to_server, Message& out);

/// SDO client for one transfer at a time, timeout on the time arguments.
class Client {
 public:
  enum class Status : std::uint8_t { kIdle, kBusy, kDone, kAborted };
  struct Result {
    Status status = Status::kIdle;
    std::uint32_t abort_code = 0;  ///< when kAborted (kTimeout if it timed out)
    std::uint32_t data = 0;        ///< upload value
    std::uint8_t size = 0;
  };

  explicit Client(std::uint64_t timeout_ns = canopen::kSdoTimeout_ms * canopen::kNsPerMs) : timeout_ns_(timeout_ns) {}
  /// Starts a transfer; nullopt if one is already running.
  std::optional<CanFrame> upload(canopen::NodeId node, std::uint16_t index, std::uint8_t sub, std::uint64_t now_ns);
  std::optional<CanFrame> download(canopen::NodeId node, std::uint16_t index, std::uint8_t sub, std::uint32_t data,
                                   std::uint8_t size, std::uint64_t now_ns);
  /// Feeds a received frame. Returns an abort frame to send if the server answered with
  /// an unexpected command specifier.
  std::optional<CanFrame> on_frame(const CanFrame& f);
  /// Timeout check: returns the abort frame (0x05040000) once when the transfer expires.
  std::optional<CanFrame> poll(std::uint64_t now_ns);
  [[nodiscard]] const Result& result() const { return result_; }
  [[nodiscard]] bool busy() const { return result_.status == Status::kBusy; }
  [[nodiscard]] const canopen::RxStats& stats() const { return stats_; }

 private:
  std::uint64_t timeout_ns_;
  std::uint64_t deadline_ns_ = 0;
  canopen::NodeId node_ = 0;
  Kind pending_ = Kind::kUploadRequest;
  std::uint16_t index_ = 0;
  std::uint8_t sub_ = 0;
  Result result_{};
  canopen::RxStats stats_{};
};

}  // namespace flexarm::hal::sdo
