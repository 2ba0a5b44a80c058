// Scaling between SI units and the integers carried on the bus. Every constant is the
// single source for the EDS default of the object named next to it (tests check that).
// The HAL hands the firmware the raw integers (joint_drive.hpp); the firmware converts
// them to its scalar in firmware/include/flexarm/fw/raw_units.hpp with these scales. The
// double scales below are compile-time constants (also the DBC factors, pdo.hpp); the
// run-time double conversions used by the host side (emulated drives, test fakes) are in
// units_si.hpp.
#pragma once

#include <cstdint>

namespace flexarm::hal::units {

inline constexpr double kPi = 3.14159265358979323846;

// ---- torque: CiA 402 0x6071 / 0x6077 are INT16 per mille of 0x6076 motor rated torque.
/// 0x6076 motor rated torque, mNm. 10 mNm -> 1 LSB = 0.01 mNm = 1e-5 Nm, range
/// +-0.32767 Nm. Measured peak joint torques of the paper's four runs (robust profile,
/// flexarm-sim fig3/4/6/7): 16/39/20, 5/13/12, 16/40/29, 11/16/18 mNm, so the range is 8x
/// the largest peak and one LSB is 0.025 % of it (docs/can-protocol.md). THE ONLY torque
/// scale constant: change it together with the EDS default and the DBC factor.
inline constexpr std::uint32_t kRatedTorque_mNm = 10;
inline constexpr double kTorqueNmPerLsb = static_cast<double>(kRatedTorque_mNm) * 1e-6;
/// INT16 min is reserved as "invalid" so the range is symmetric.
inline constexpr std::int16_t kInt16Invalid = -32768;
inline constexpr std::int16_t kInt16Max = 32767;

// ---- position: CiA 402 0x6064 INT32 encoder increments at the joint output.
/// 0x608F:01 encoder increments per 0x608F:02 = 1 revolution (20-bit absolute encoder
/// at the joint output). 1 count = 2 pi / 2^20 = 5.992e-6 rad; range +-2048 rev.
inline constexpr std::uint32_t kEncoderCountsPerRev = 1048576;  // 2^20
inline constexpr double kRadPerCount = 2.0 * kPi / static_cast<double>(kEncoderCountsPerRev);

// ---- velocity: manufacturer object 0x2010 INT16 (0x606C is INT32 and does not fit the
// 8-byte feedback PDO). 1 LSB = kVelocityCountsPerSecPerLsb counts/s (0x2011).
/// 16 counts/s = 9.587e-5 rad/s per LSB; range +-524272 counts/s = +-3.1415 rad/s. The
/// LSB is multiplied by the tip feedback gain K_d = 200 1/s in the control law, so it sets
/// the torque noise floor: 9.6e-5 rad/s is 8x finer than the former 8 counts/s at 65536
/// counts/rev (7.7e-4 rad/s). The measured peak joint speeds of the paper's four runs
/// (flexarm-sim fig3/4/6/7) are at most 0.59 rad/s, so the range is 5x the largest peak;
/// the controller's joint speed limit (fw::ControlParams::joint_speed_limit_rad_s =
/// 3.0 rad/s) lies inside it, so even a saturated reading trips the limit.
inline constexpr std::uint16_t kVelocityCountsPerSecPerLsb = 16;
inline constexpr double kRadPerSecPerLsb = kRadPerCount * static_cast<double>(kVelocityCountsPerSecPerLsb);

// ---- deflection: gauge manufacturer object 0x2100 INT32, 1 nm per LSB (0x2101).
/// Range +-2.147 m (base deflection limit 0.05 m), resolution far below the sensor noise.
inline constexpr std::uint32_t kDeflectionNmPerLsb = 1;
/// INT32 min in 0x2100 is reserved as "sensor fault, no valid reading" (a NaN or infinite
/// deflection; docs/can-protocol.md "Gauge sensor fault"), so the range is symmetric.
inline constexpr std::int32_t kInt32Invalid = -2147483647 - 1;
inline constexpr double kDeflectionMPerLsb = static_cast<double>(kDeflectionNmPerLsb) * 1e-9;

}  // namespace flexarm::hal::units
