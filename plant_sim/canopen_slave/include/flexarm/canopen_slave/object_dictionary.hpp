// A fixed, table-driven object dictionary (CiA 301 7.4) for the SDO server of an emulated
// node (slave side: plant_sim/nodes and tests use it; the master has none): the drive's
// and the gauge's entries, with types, access, limits and defaults. No heap: the values
// live in a fixed array inside the dictionary object. The tables are the single source
// the EDS files are checked against.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "flexarm/hal/canopen.hpp"

namespace flexarm::slave::od {

namespace canopen = hal::canopen;

/// CiA 301 Table 44 data type indices (as written in EDS DataType=).
enum class DataType : std::uint8_t {
  kInt8 = 0x02,
  kInt16 = 0x03,
  kInt32 = 0x04,
  kUint8 = 0x05,
  kUint16 = 0x06,
  kUint32 = 0x07,
};
constexpr std::uint8_t size_of(DataType t) {
  switch (t) {
    case DataType::kInt8:
    case DataType::kUint8: return 1;
    case DataType::kInt16:
    case DataType::kUint16: return 2;
    case DataType::kInt32:
    case DataType::kUint32: return 4;
  }
  return 0;
}
constexpr bool is_signed(DataType t) { return t == DataType::kInt8 || t == DataType::kInt16 || t == DataType::kInt32; }

enum class Access : std::uint8_t { kConst, kRo, kRw, kWo };  ///< EDS AccessType const/ro/rw/wo

struct Entry {
  std::uint16_t index;
  std::uint8_t sub;
  const char* name;
  DataType type;
  Access access;
  bool pdo_mappable;
  std::int64_t default_value;  ///< (+ node id if plus_node: EDS "$NODEID+...")
  bool plus_node;
  std::int64_t min;  ///< write limits (inclusive)
  std::int64_t max;
};

/// The drive's dictionary (CiA 301 + CiA 402 CST subset), docs/can-protocol.md.
std::span<const Entry> drive_entries();
/// The gauge's dictionary (CiA 301 + manufacturer objects).
std::span<const Entry> gauge_entries();

inline constexpr std::size_t kMaxEntries = 64;

/// Storage + lookup. Values are stored as the raw (sign-extended) integer.
class Dictionary {
 public:
  Dictionary(std::span<const Entry> entries, canopen::NodeId node);
  [[nodiscard]] const Entry* find(std::uint16_t index, std::uint8_t sub) const;
  [[nodiscard]] bool index_exists(std::uint16_t index) const;
  /// SDO read: 0 or an abort code; raw little-endian value bits and size.
  std::uint32_t read(std::uint16_t index, std::uint8_t sub, std::uint32_t& raw, std::uint8_t& size) const;
  /// SDO write of `size` bytes (0: unspecified). 0 or an abort code.
  std::uint32_t write(std::uint16_t index, std::uint8_t sub, std::uint32_t raw, std::uint8_t size);
  /// Device-side access (bypasses access rights, not limits). False if absent.
  bool set(std::uint16_t index, std::uint8_t sub, std::int64_t value);
  [[nodiscard]] std::int64_t get(std::uint16_t index, std::uint8_t sub) const;
  [[nodiscard]] canopen::NodeId node() const { return node_; }

 private:
  [[nodiscard]] std::ptrdiff_t slot(std::uint16_t index, std::uint8_t sub) const;
  std::span<const Entry> entries_;
  std::array<std::int64_t, kMaxEntries> values_{};
  canopen::NodeId node_;
};

}  // namespace flexarm::slave::od
