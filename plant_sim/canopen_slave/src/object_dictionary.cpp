// The drive's and the gauge's object dictionaries (see object_dictionary.hpp).
#include "flexarm/canopen_slave/object_dictionary.hpp"

#include "flexarm/hal/cia402.hpp"
#include "flexarm/hal/pdo.hpp"
#include "flexarm/hal/sdo.hpp"
#include "flexarm/hal/units.hpp"
#include "flexarm/hal/od_index.hpp"

namespace flexarm::slave::od {

namespace cia402 = hal::cia402;
namespace obj = hal::obj;
namespace pdo = hal::pdo;
namespace sdo = hal::sdo;
namespace units = hal::units;

namespace {
using T = DataType;
using A = Access;
namespace co = canopen;

constexpr std::int64_t lo(T t) {
  switch (t) {
    case T::kInt8: return -128;
    case T::kInt16: return -32768;
    case T::kInt32: return -2147483647LL - 1;
    default: return 0;
  }
}
constexpr std::int64_t hi(T t) {
  switch (t) {
    case T::kInt8: return 127;
    case T::kInt16: return 32767;
    case T::kInt32: return 2147483647LL;
    case T::kUint8: return 255;
    case T::kUint16: return 65535;
    case T::kUint32: return 4294967295LL;
  }
  return 0;
}
/// Entry with the type's full range as write limits.
constexpr Entry e(std::uint16_t index, std::uint8_t sub, const char* name, T t, A a, std::int64_t def,
                  bool mappable = false, bool plus_node = false) {
  return Entry{index, sub, name, t, a, mappable, def, plus_node, lo(t), hi(t)};
}
constexpr Entry lim(Entry x, std::int64_t min, std::int64_t max) {
  x.min = min;
  x.max = max;
  return x;
}
constexpr std::int64_t map(const pdo::Def& d, std::uint8_t i) { return d.entries[i].mapping(); }

constexpr Entry kDrive[] = {
    e(obj::kDeviceType, 0, "Device type", T::kUint32, A::kRo, 0x00020192),  // CiA 402, servo drive
    e(obj::kErrorRegister, 0, "Error register", T::kUint8, A::kRo, 0),
    e(obj::kCobIdSync, 0, "COB-ID SYNC", T::kUint32, A::kRo, co::cob::kSync),
    e(obj::kCommCyclePeriod, 0, "Communication cycle period", T::kUint32, A::kRo, co::kCyclePeriod_us),
    e(obj::kSyncWindowLength, 0, "Synchronous window length", T::kUint32, A::kRo, co::kSyncWindow_us),
    e(obj::kCobIdEmcy, 0, "COB-ID EMCY", T::kUint32, A::kRo, co::cob::kEmcy, false, true),
    e(obj::kConsumerHeartbeat, 0, "Consumer heartbeat time", T::kUint8, A::kRo, 1),
    e(obj::kConsumerHeartbeat, 1, "Consumer heartbeat time 1", T::kUint32, A::kRw,
      (std::int64_t{co::kMasterNodeId} << 16) | co::kHeartbeatConsumer_ms),
    e(obj::kProducerHeartbeat, 0, "Producer heartbeat time", T::kUint16, A::kRw, co::kHeartbeatProducer_ms),
    e(obj::kIdentity, 0, "Identity object", T::kUint8, A::kRo, 1),
    e(obj::kIdentity, 1, "Vendor-ID", T::kUint32, A::kRo, 0),
    e(obj::rpdo_comm(1), 0, "RPDO1 communication parameter", T::kUint8, A::kRo, 5),
    e(obj::rpdo_comm(1), obj::kPdoCobIdSub, "COB-ID used by RPDO", T::kUint32, A::kRo, pdo::kDriveRpdo1.cob_base, false,
      true),
    e(obj::rpdo_comm(1), obj::kPdoTransmissionTypeSub, "Transmission type", T::kUint8, A::kRo,
      pdo::kDriveRpdo1.transmission_type),
    e(obj::rpdo_comm(1), obj::kPdoEventTimerSub, "Event timer", T::kUint16, A::kRw,
      pdo::kDriveRpdo1.event_timer_ms),  // deadline, 0 = off
    e(obj::rpdo_comm(2), 0, "RPDO2 communication parameter", T::kUint8, A::kRo, 2),
    e(obj::rpdo_comm(2), obj::kPdoCobIdSub, "COB-ID used by RPDO", T::kUint32, A::kRo, pdo::kDriveRpdo2.cob_base, false,
      true),
    e(obj::rpdo_comm(2), obj::kPdoTransmissionTypeSub, "Transmission type", T::kUint8, A::kRo,
      pdo::kDriveRpdo2.transmission_type),
    e(obj::rpdo_mapping(1), 0, "RPDO1 mapping parameter", T::kUint8, A::kRo, pdo::kDriveRpdo1.n_entries),
    e(obj::rpdo_mapping(1), 1, "Mapped object 1", T::kUint32, A::kRo, map(pdo::kDriveRpdo1, 0)),
    e(obj::rpdo_mapping(2), 0, "RPDO2 mapping parameter", T::kUint8, A::kRo, pdo::kDriveRpdo2.n_entries),
    e(obj::rpdo_mapping(2), 1, "Mapped object 1", T::kUint32, A::kRo, map(pdo::kDriveRpdo2, 0)),
    e(obj::tpdo_comm(1), 0, "TPDO1 communication parameter", T::kUint8, A::kRo, 5),
    e(obj::tpdo_comm(1), obj::kPdoCobIdSub, "COB-ID used by TPDO", T::kUint32, A::kRo,
      pdo::kDriveTpdo1.cob_base | pdo::kCobIdNoRtr, false, true),
    e(obj::tpdo_comm(1), obj::kPdoTransmissionTypeSub, "Transmission type", T::kUint8, A::kRo,
      pdo::kDriveTpdo1.transmission_type),
    e(obj::tpdo_comm(1), obj::kPdoInhibitTimeSub, "Inhibit time", T::kUint16, A::kRo, pdo::kDriveTpdo1.inhibit_100us),
    e(obj::tpdo_comm(1), obj::kPdoEventTimerSub, "Event timer", T::kUint16, A::kRo, pdo::kDriveTpdo1.event_timer_ms),
    e(obj::tpdo_comm(2), 0, "TPDO2 communication parameter", T::kUint8, A::kRo, 5),
    e(obj::tpdo_comm(2), obj::kPdoCobIdSub, "COB-ID used by TPDO", T::kUint32, A::kRo,
      pdo::kDriveTpdo2.cob_base | pdo::kCobIdNoRtr, false, true),
    e(obj::tpdo_comm(2), obj::kPdoTransmissionTypeSub, "Transmission type", T::kUint8, A::kRo,
      pdo::kDriveTpdo2.transmission_type),
    e(obj::tpdo_comm(2), obj::kPdoInhibitTimeSub, "Inhibit time", T::kUint16, A::kRo, pdo::kDriveTpdo2.inhibit_100us),
    e(obj::tpdo_comm(2), obj::kPdoEventTimerSub, "Event timer", T::kUint16, A::kRo, pdo::kDriveTpdo2.event_timer_ms),
    e(obj::tpdo_mapping(1), 0, "TPDO1 mapping parameter", T::kUint8, A::kRo, pdo::kDriveTpdo1.n_entries),
    e(obj::tpdo_mapping(1), 1, "Mapped object 1", T::kUint32, A::kRo, map(pdo::kDriveTpdo1, 0)),
    e(obj::tpdo_mapping(1), 2, "Mapped object 2", T::kUint32, A::kRo, map(pdo::kDriveTpdo1, 1)),
    e(obj::tpdo_mapping(1), 3, "Mapped object 3", T::kUint32, A::kRo, map(pdo::kDriveTpdo1, 2)),
    e(obj::tpdo_mapping(2), 0, "TPDO2 mapping parameter", T::kUint8, A::kRo, pdo::kDriveTpdo2.n_entries),
    e(obj::tpdo_mapping(2), 1, "Mapped object 1", T::kUint32, A::kRo, map(pdo::kDriveTpdo2, 0)),
    e(obj::kVelocityActualScaled, 0, "Velocity actual value scaled", T::kInt16, A::kRo, 0, true),
    e(obj::kVelocityScaling, 0, "Velocity scaling counts per s per LSB", T::kUint16, A::kConst,
      units::kVelocityCountsPerSecPerLsb),
    lim(e(obj::kAbortConnectionOption, 0, "Abort connection option code", T::kInt16, A::kRw,
          cia402::kAbortConnectionFault),
        0, 3),
    e(obj::kControlword, 0, "Controlword", T::kUint16, A::kRw, 0, true),
    e(obj::kStatusword, 0, "Statusword", T::kUint16, A::kRo, 0, true),
    lim(e(obj::kQuickStopOption, 0, "Quick stop option code", T::kInt16, A::kRw, cia402::kQuickStopOptionDefault), 0,
        8),
    lim(e(obj::kModesOfOperation, 0, "Modes of operation", T::kInt8, A::kRw, cia402::kModeCyclicSyncTorque),
        cia402::kModeCyclicSyncTorque, cia402::kModeCyclicSyncTorque),
    e(obj::kModesOfOperationDisplay, 0, "Modes of operation display", T::kInt8, A::kRo, cia402::kModeCyclicSyncTorque),
    e(obj::kPositionActual, 0, "Position actual value", T::kInt32, A::kRo, 0, true),
    lim(e(obj::kTargetTorque, 0, "Target torque", T::kInt16, A::kRw, 0, true), -32767, 32767),
    lim(e(obj::kMaxTorque, 0, "Max torque", T::kUint16, A::kRw, 32767), 0, 32767),
    e(obj::kMotorRatedTorque, 0, "Motor rated torque", T::kUint32, A::kConst, units::kRatedTorque_mNm),
    e(obj::kTorqueActual, 0, "Torque actual value", T::kInt16, A::kRo, 0, true),
    e(obj::kEncoderResolution, 0, "Position encoder resolution", T::kUint8, A::kRo, 2),
    e(obj::kEncoderResolution, 1, "Encoder increments", T::kUint32, A::kConst, units::kEncoderCountsPerRev),
    e(obj::kEncoderResolution, 2, "Motor revolutions", T::kUint32, A::kConst, 1),
    e(obj::kSupportedDriveModes, 0, "Supported drive modes", T::kUint32, A::kConst, cia402::kSupportedModesCst),
};

constexpr Entry kGauge[] = {
    e(obj::kDeviceType, 0, "Device type", T::kUint32, A::kRo, 0),  // no standard device profile
    e(obj::kErrorRegister, 0, "Error register", T::kUint8, A::kRo, 0),
    e(obj::kCobIdSync, 0, "COB-ID SYNC", T::kUint32, A::kRo, co::cob::kSync),
    e(obj::kCommCyclePeriod, 0, "Communication cycle period", T::kUint32, A::kRo, co::kCyclePeriod_us),
    e(obj::kSyncWindowLength, 0, "Synchronous window length", T::kUint32, A::kRo, co::kSyncWindow_us),
    e(obj::kCobIdEmcy, 0, "COB-ID EMCY", T::kUint32, A::kRo, co::cob::kEmcy, false, true),
    e(obj::kProducerHeartbeat, 0, "Producer heartbeat time", T::kUint16, A::kRw, co::kHeartbeatProducer_ms),
    e(obj::kIdentity, 0, "Identity object", T::kUint8, A::kRo, 1),
    e(obj::kIdentity, 1, "Vendor-ID", T::kUint32, A::kRo, 0),
    e(obj::tpdo_comm(1), 0, "TPDO1 communication parameter", T::kUint8, A::kRo, 5),
    e(obj::tpdo_comm(1), obj::kPdoCobIdSub, "COB-ID used by TPDO", T::kUint32, A::kRo,
      pdo::kGaugeTpdo1.cob_base | pdo::kCobIdNoRtr, false, true),
    e(obj::tpdo_comm(1), obj::kPdoTransmissionTypeSub, "Transmission type", T::kUint8, A::kRo,
      pdo::kGaugeTpdo1.transmission_type),
    e(obj::tpdo_comm(1), obj::kPdoInhibitTimeSub, "Inhibit time", T::kUint16, A::kRo, pdo::kGaugeTpdo1.inhibit_100us),
    e(obj::tpdo_comm(1), obj::kPdoEventTimerSub, "Event timer", T::kUint16, A::kRo, pdo::kGaugeTpdo1.event_timer_ms),
    e(obj::tpdo_mapping(1), 0, "TPDO1 mapping parameter", T::kUint8, A::kRo, pdo::kGaugeTpdo1.n_entries),
    e(obj::tpdo_mapping(1), 1, "Mapped object 1", T::kUint32, A::kRo, map(pdo::kGaugeTpdo1, 0)),
    e(obj::kBaseDeflection, 0, "Base deflection", T::kInt32, A::kRo, 0, true),
    e(obj::kDeflectionResolution, 0, "Deflection resolution nm per LSB", T::kUint32, A::kConst,
      units::kDeflectionNmPerLsb),
};
static_assert(std::size(kDrive) <= kMaxEntries && std::size(kGauge) <= kMaxEntries);

std::int64_t sign_extend(std::uint32_t raw, std::uint8_t size, bool is_signed_type) {
  const std::uint32_t mask = size >= 4 ? 0xFFFFFFFFu : ((1u << (8u * size)) - 1u);
  const std::uint32_t v = raw & mask;
  if (!is_signed_type) return static_cast<std::int64_t>(v);
  const std::uint32_t sign = 1u << (8u * size - 1u);
  return (v & sign) != 0 ? static_cast<std::int64_t>(v) - (std::int64_t{1} << (8u * size))
                         : static_cast<std::int64_t>(v);
}
}  // namespace

std::span<const Entry> drive_entries() { return kDrive; }
std::span<const Entry> gauge_entries() { return kGauge; }

Dictionary::Dictionary(std::span<const Entry> entries, canopen::NodeId node)
    : entries_(entries.size() <= kMaxEntries ? entries : entries.first(kMaxEntries)), node_(node) {
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    values_[i] = entries_[i].default_value + (entries_[i].plus_node ? node : 0);
  }
}

std::ptrdiff_t Dictionary::slot(std::uint16_t index, std::uint8_t sub) const {
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    if (entries_[i].index == index && entries_[i].sub == sub) return static_cast<std::ptrdiff_t>(i);
  }
  return -1;
}
const Entry* Dictionary::find(std::uint16_t index, std::uint8_t sub) const {
  const auto i = slot(index, sub);
  return i < 0 ? nullptr : &entries_[static_cast<std::size_t>(i)];
}
bool Dictionary::index_exists(std::uint16_t index) const {
  for (const auto& x : entries_) {
    if (x.index == index) return true;
  }
  return false;
}

std::uint32_t Dictionary::read(std::uint16_t index, std::uint8_t sub, std::uint32_t& raw, std::uint8_t& size) const {
  const auto i = slot(index, sub);
  if (i < 0) return index_exists(index) ? sdo::abort_code::kNoSubindex : sdo::abort_code::kNoObject;
  const Entry& x = entries_[static_cast<std::size_t>(i)];
  if (x.access == Access::kWo) return sdo::abort_code::kWriteOnly;
  size = size_of(x.type);
  const std::uint32_t mask = size >= 4 ? 0xFFFFFFFFu : ((1u << (8u * size)) - 1u);
  raw = static_cast<std::uint32_t>(values_[static_cast<std::size_t>(i)]) & mask;
  return 0;
}

std::uint32_t Dictionary::write(std::uint16_t index, std::uint8_t sub, std::uint32_t raw, std::uint8_t size) {
  const auto i = slot(index, sub);
  if (i < 0) return index_exists(index) ? sdo::abort_code::kNoSubindex : sdo::abort_code::kNoObject;
  const Entry& x = entries_[static_cast<std::size_t>(i)];
  if (x.access == Access::kRo || x.access == Access::kConst) return sdo::abort_code::kReadOnly;
  const std::uint8_t n = size_of(x.type);
  if (size != 0 && size > n) return sdo::abort_code::kLengthTooHigh;
  if (size != 0 && size < n) return sdo::abort_code::kLengthTooLow;
  const std::int64_t v = sign_extend(raw, n, is_signed(x.type));
  if (x.min == x.max && v != x.min) return sdo::abort_code::kInvalidValue;
  if (v > x.max) return sdo::abort_code::kValueTooHigh;
  if (v < x.min) return sdo::abort_code::kValueTooLow;
  values_[static_cast<std::size_t>(i)] = v;
  return 0;
}

bool Dictionary::set(std::uint16_t index, std::uint8_t sub, std::int64_t value) {
  const auto i = slot(index, sub);
  if (i < 0) return false;
  const Entry& x = entries_[static_cast<std::size_t>(i)];
  if (value < lo(x.type) || value > hi(x.type)) return false;
  values_[static_cast<std::size_t>(i)] = value;
  return true;
}
std::int64_t Dictionary::get(std::uint16_t index, std::uint8_t sub) const {
  const auto i = slot(index, sub);
  return i < 0 ? 0 : values_[static_cast<std::size_t>(i)];
}

}  // namespace flexarm::slave::od
