// The one fixed PDO mapping of the flexarm bus (docs/can-protocol.md "PDOs") as a
// constexpr table, plus the codecs. The same table backs the SDO-readable 0x14xx/0x16xx/
// 0x18xx/0x1Axx entries (object_dictionary.hpp) and is checked against the EDS and DBC
// files by tests/unit/hal.
//
//   drive N (1..3)   RPDO1 0x200+N  sync (type 1)   DLC 2  0x6071 target torque   INT16
//                    RPDO2 0x300+N  event (255)     DLC 2  0x6040 controlword     UINT16
//                    TPDO1 0x180+N  sync (type 1)   DLC 8  0x6064 position actual INT32
//                                                          0x2010 velocity (scaled) INT16
//                                                          0x6077 torque actual   INT16
//                    TPDO2 0x280+N  event (255)     DLC 2  0x6041 statusword      UINT16
//                                   inhibit 10 ms, event timer 100 ms
//   gauge (4)        TPDO1 0x184    sync (type 1)   DLC 4  0x2100 deflection      INT32
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "flexarm/hal/bytes.hpp"
#include "flexarm/hal/can.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/od_index.hpp"
#include "flexarm/hal/units.hpp"

namespace flexarm::hal::pdo {

/// One mapped object: CiA 301 mapping entry index<<16 | sub<<8 | bit length.
struct Entry {
  const char* name;  ///< signal name used in the DBC file
  std::uint16_t index;
  std::uint8_t sub;
  std::uint8_t bits;
  bool is_signed;
  double si_per_lsb;  ///< DBC factor
  const char* unit;   ///< DBC unit
  [[nodiscard]] constexpr std::uint32_t mapping() const {
    return (static_cast<std::uint32_t>(index) << 16) | (static_cast<std::uint32_t>(sub) << 8) | bits;
  }
};

/// 0x14xx:01 / 0x18xx:01 bit 30 (CiA 301 7.5.2.35): set = no RTR allowed on this PDO. The
/// nodes do not answer RTRs, so every TPDO COB-ID object carries it.
inline constexpr std::uint32_t kCobIdNoRtr = 0x40000000u;

enum class Direction : std::uint8_t { kRx, kTx };  ///< seen from the device (RPDO / TPDO)

struct Def {
  const char* name;  ///< DBC message name suffix
  Direction dir;
  std::uint8_t number;             ///< PDO number 1..4 -> 0x1400/0x1600/0x1800/0x1A00 + n-1
  std::uint32_t cob_base;          ///< predefined connection set base (+ node id)
  std::uint8_t transmission_type;  ///< 1: synchronous every SYNC; 255: event-driven
  std::uint16_t inhibit_100us;     ///< 0x18xx:03 (TPDO only)
  std::uint16_t event_timer_ms;    ///< 0x14xx:05 deadline (RPDO) / 0x18xx:05 timer (TPDO)
  std::uint8_t dlc;
  const Entry* entries;
  std::uint8_t n_entries;
  [[nodiscard]] constexpr std::uint16_t comm_index() const {
    return dir == Direction::kRx ? obj::rpdo_comm(number) : obj::tpdo_comm(number);
  }
  [[nodiscard]] constexpr std::uint16_t map_index() const {
    return dir == Direction::kRx ? obj::rpdo_mapping(number) : obj::tpdo_mapping(number);
  }
  [[nodiscard]] constexpr std::uint32_t cob_id(canopen::NodeId node) const { return cob_base + node; }
};

inline constexpr Entry kTargetTorque{"target_torque", obj::kTargetTorque, 0, 16, true, units::kTorqueNmPerLsb, "Nm"};
inline constexpr Entry kControlword{"controlword", obj::kControlword, 0, 16, false, 1.0, ""};
inline constexpr Entry kDriveFeedback[] = {
    {"position", obj::kPositionActual, 0, 32, true, units::kRadPerCount, "rad"},
    {"velocity", obj::kVelocityActualScaled, 0, 16, true, units::kRadPerSecPerLsb, "rad/s"},
    {"torque", obj::kTorqueActual, 0, 16, true, units::kTorqueNmPerLsb, "Nm"},
};
inline constexpr Entry kStatusword{"statusword", obj::kStatusword, 0, 16, false, 1.0, ""};
inline constexpr Entry kDeflection{"deflection", obj::kBaseDeflection, 0, 32, true, units::kDeflectionMPerLsb, "m"};

inline constexpr Def kDriveRpdo1{
    "TORQUE_CMD", Direction::kRx, 1, canopen::cob::kRpdo1, 1, 0, canopen::kRpdoDeadline_ms, 2, &kTargetTorque, 1};
inline constexpr Def kDriveRpdo2{"CONTROL", Direction::kRx, 2, canopen::cob::kRpdo2, 255, 0, 0, 2, &kControlword, 1};
inline constexpr Def kDriveTpdo1{"FEEDBACK", Direction::kTx, 1, canopen::cob::kTpdo1, 1, 0, 0, 8, kDriveFeedback, 3};
inline constexpr Def kDriveTpdo2{"STATUS",
                                 Direction::kTx,
                                 2,
                                 canopen::cob::kTpdo2,
                                 255,
                                 canopen::kStatusInhibit_100us,
                                 canopen::kStatusEventTimer_ms,
                                 2,
                                 &kStatusword,
                                 1};
inline constexpr Def kGaugeTpdo1{"DEFLECTION", Direction::kTx, 1, canopen::cob::kTpdo1, 1, 0, 0, 4, &kDeflection, 1};

inline constexpr const Def* kDrivePdos[] = {&kDriveRpdo1, &kDriveRpdo2, &kDriveTpdo1, &kDriveTpdo2};
inline constexpr const Def* kGaugePdos[] = {&kGaugeTpdo1};

/// The PDOs of a node of the table (canopen::kNodes), by its role.
constexpr std::span<const Def* const> pdos_of(canopen::NodeRole r) {
  return r == canopen::NodeRole::kDrive ? std::span<const Def* const>(kDrivePdos)
                                        : std::span<const Def* const>(kGaugePdos);
}
/// The synchronous TPDO a node answers every SYNC with (the cycle's arrival bit).
constexpr const Def& sync_feedback_of(canopen::NodeRole r) {
  return r == canopen::NodeRole::kDrive ? kDriveTpdo1 : kGaugeTpdo1;
}

/// Sum of mapped bits == 8 * DLC, for every PDO (checked at compile time below).
constexpr bool consistent(const Def& d) {
  unsigned bits = 0;
  for (std::uint8_t i = 0; i < d.n_entries; ++i) bits += d.entries[i].bits;
  return bits == 8u * d.dlc && d.dlc <= CanFrame::kMaxClassicalLen;
}
static_assert(consistent(kDriveRpdo1) && consistent(kDriveRpdo2) && consistent(kDriveTpdo1) &&
              consistent(kDriveTpdo2) && consistent(kGaugeTpdo1));

// ---------------------------------------------------------------- codecs
using canopen::DecodeStatus;
using canopen::NodeId;

struct TorqueCommand {
  std::int16_t target_torque_permille = 0;  ///< 0x6071, per mille of 0x6076
  friend bool operator==(const TorqueCommand&, const TorqueCommand&) = default;
};
struct Control {
  std::uint16_t controlword = 0;  ///< 0x6040
  friend bool operator==(const Control&, const Control&) = default;
};
struct Feedback {
  std::int32_t position_counts = 0;  ///< 0x6064
  std::int16_t velocity_lsb = 0;     ///< 0x2010, 16 counts/s per LSB
  std::int16_t torque_permille = 0;  ///< 0x6077
  friend bool operator==(const Feedback&, const Feedback&) = default;
};
struct Status {
  std::uint16_t statusword = 0;  ///< 0x6041
  friend bool operator==(const Status&, const Status&) = default;
};
struct Deflection {
  std::int32_t deflection_lsb = 0;  ///< 0x2100, 1 nm per LSB
  friend bool operator==(const Deflection&, const Deflection&) = default;
};

CanFrame encode(NodeId node, const TorqueCommand& m);
CanFrame encode(NodeId node, const Control& m);
CanFrame encode(NodeId node, const Feedback& m);
CanFrame encode(NodeId node, const Status& m);
CanFrame encode(NodeId node, const Deflection& m);
/// The same frames as encode(), written into f in place (set_classical: f's bytes past 8
/// are not touched). The master's command batch uses them; inline (every cycle, per drive).
inline void encode_into(CanFrame& f, NodeId node, const TorqueCommand& m) {
  set_classical(f, kDriveRpdo1.cob_id(node), kDriveRpdo1.dlc);
  le::put_i16(f.data.data(), m.target_torque_permille);
}
inline void encode_into(CanFrame& f, NodeId node, const Control& m) {
  set_classical(f, kDriveRpdo2.cob_id(node), kDriveRpdo2.dlc);
  le::put_u16(f.data.data(), m.controlword);
}

/// Decoders: COB-ID must be the PDO's for this node, data frame, DLC exact. INT16 fields
/// holding -32768 (reserved invalid, units.hpp) are kOutOfRange. Inline: the master
/// decodes every synchronous PDO of every cycle with them.
constexpr DecodeStatus check(const CanFrame& f, const Def& d, NodeId node) {
  if (f.id != d.cob_id(node)) return DecodeStatus::kWrongId;
  if (f.rtr) return DecodeStatus::kRtr;
  if (f.len != d.dlc) return DecodeStatus::kWrongLen;
  return DecodeStatus::kOk;
}
inline DecodeStatus decode(const CanFrame& f, NodeId node, TorqueCommand& out) {
  if (const auto st = check(f, kDriveRpdo1, node); st != DecodeStatus::kOk) return st;
  const std::int16_t t = le::get_i16(f.data.data());
  if (t == units::kInt16Invalid) return DecodeStatus::kOutOfRange;
  out.target_torque_permille = t;
  return DecodeStatus::kOk;
}
inline DecodeStatus decode(const CanFrame& f, NodeId node, Control& out) {
  if (const auto st = check(f, kDriveRpdo2, node); st != DecodeStatus::kOk) return st;
  out.controlword = le::get_u16(f.data.data());
  return DecodeStatus::kOk;
}
inline DecodeStatus decode(const CanFrame& f, NodeId node, Feedback& out) {
  if (const auto st = check(f, kDriveTpdo1, node); st != DecodeStatus::kOk) return st;
  const std::int16_t v = le::get_i16(&f.data[4]);
  const std::int16_t t = le::get_i16(&f.data[6]);
  if (v == units::kInt16Invalid || t == units::kInt16Invalid) return DecodeStatus::kOutOfRange;
  out.position_counts = le::get_i32(f.data.data());
  out.velocity_lsb = v;
  out.torque_permille = t;
  return DecodeStatus::kOk;
}
inline DecodeStatus decode(const CanFrame& f, NodeId node, Status& out) {
  if (const auto st = check(f, kDriveTpdo2, node); st != DecodeStatus::kOk) return st;
  out.statusword = le::get_u16(f.data.data());
  return DecodeStatus::kOk;
}
inline DecodeStatus decode(const CanFrame& f, NodeId node, Deflection& out) {
  if (const auto st = check(f, kGaugeTpdo1, node); st != DecodeStatus::kOk) return st;
  out.deflection_lsb = le::get_i32(f.data.data());
  // The gauge's "sensor fault" value (units::kInt32Invalid): not a deflection.
  return out.deflection_lsb == units::kInt32Invalid ? DecodeStatus::kOutOfRange : DecodeStatus::kOk;
}

}  // namespace flexarm::hal::pdo
