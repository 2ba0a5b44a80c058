// Object-dictionary indices used on flexarm's bus: the one place they are named. The
// nodes' dictionaries (object_dictionary.cpp), the PDO mappings (pdo.hpp), the master's
// start-up configuration (firmware startup.hpp) and the emulated nodes (plant_sim) all
// take them from here. Sources: CiA 301 v4.2 Table 47 (communication profile area
// 0x1000-0x1FFF), CiA 402-2 (drive profile 0x6000-0x67FF), manufacturer area
// 0x2000-0x5FFF as documented in docs/can-protocol.md.
#pragma once

#include <cstdint>

namespace flexarm::hal::obj {

// ---- CiA 301 communication profile area
inline constexpr std::uint16_t kCommunicationFirst = 0x1000;  ///< first object reset by NMT reset communication
inline constexpr std::uint16_t kCommunicationLast = 0x1FFF;   ///< last one
inline constexpr std::uint16_t kDeviceType = 0x1000;
inline constexpr std::uint16_t kErrorRegister = 0x1001;
inline constexpr std::uint16_t kCobIdSync = 0x1005;
inline constexpr std::uint16_t kCommCyclePeriod = 0x1006;
inline constexpr std::uint16_t kSyncWindowLength = 0x1007;
inline constexpr std::uint16_t kCobIdEmcy = 0x1014;
inline constexpr std::uint16_t kConsumerHeartbeat = 0x1016;
inline constexpr std::uint16_t kProducerHeartbeat = 0x1017;
inline constexpr std::uint16_t kIdentity = 0x1018;
inline constexpr std::uint16_t kRpdoCommFirst = 0x1400;     ///< RPDO n: 0x1400 + n - 1
inline constexpr std::uint16_t kRpdoMappingFirst = 0x1600;  ///< RPDO n: 0x1600 + n - 1
inline constexpr std::uint16_t kTpdoCommFirst = 0x1800;     ///< TPDO n: 0x1800 + n - 1
inline constexpr std::uint16_t kTpdoMappingFirst = 0x1A00;  ///< TPDO n: 0x1A00 + n - 1
/// PDO communication parameter subindices (CiA 301 7.5.2.35/37).
inline constexpr std::uint8_t kPdoCobIdSub = 1;
inline constexpr std::uint8_t kPdoTransmissionTypeSub = 2;
inline constexpr std::uint8_t kPdoInhibitTimeSub = 3;
inline constexpr std::uint8_t kPdoEventTimerSub = 5;  ///< RPDO: deadline; TPDO: event timer

constexpr std::uint16_t rpdo_comm(std::uint8_t n) { return static_cast<std::uint16_t>(kRpdoCommFirst + n - 1); }
constexpr std::uint16_t rpdo_mapping(std::uint8_t n) { return static_cast<std::uint16_t>(kRpdoMappingFirst + n - 1); }
constexpr std::uint16_t tpdo_comm(std::uint8_t n) { return static_cast<std::uint16_t>(kTpdoCommFirst + n - 1); }
constexpr std::uint16_t tpdo_mapping(std::uint8_t n) { return static_cast<std::uint16_t>(kTpdoMappingFirst + n - 1); }

// ---- manufacturer area (docs/can-protocol.md)
inline constexpr std::uint16_t kVelocityActualScaled = 0x2010;  ///< drives: INT16 velocity
inline constexpr std::uint16_t kVelocityScaling = 0x2011;       ///< drives: counts/s per LSB
inline constexpr std::uint16_t kBaseDeflection = 0x2100;        ///< gauge: INT32 deflection
inline constexpr std::uint16_t kDeflectionResolution = 0x2101;  ///< gauge: nm per LSB

// ---- CiA 402 drive profile
inline constexpr std::uint16_t kAbortConnectionOption = 0x6007;
inline constexpr std::uint16_t kControlword = 0x6040;
inline constexpr std::uint16_t kStatusword = 0x6041;
inline constexpr std::uint16_t kQuickStopOption = 0x605A;
inline constexpr std::uint16_t kModesOfOperation = 0x6060;
inline constexpr std::uint16_t kModesOfOperationDisplay = 0x6061;
inline constexpr std::uint16_t kPositionActual = 0x6064;
inline constexpr std::uint16_t kTargetTorque = 0x6071;
inline constexpr std::uint16_t kMaxTorque = 0x6072;
inline constexpr std::uint16_t kMotorRatedTorque = 0x6076;
inline constexpr std::uint16_t kTorqueActual = 0x6077;
inline constexpr std::uint16_t kEncoderResolution = 0x608F;
inline constexpr std::uint16_t kSupportedDriveModes = 0x6502;

}  // namespace flexarm::hal::obj
