// The firmware's conversion between the raw bus integers the HAL hands over
// (hal::JointDriveState, hal::StrainGaugeState, hal::JointDrive::set_target_torque) and
// the controller scalar T. The scales are hal/units.hpp's (the single source of every
// unit constant, next to the EDS defaults): encoder counts (0x6064), velocity LSB
// (0x2010), torque per mille of the rated torque (0x6071 / 0x6077), gauge nm LSB (0x2100);
// and the clock's nanoseconds (hal::Clock) as the control law's time.
//
// For arithmetic T each conversion is one multiplication (one division for the torque
// command) in T by the scale converted to T at compile time, so a float controller does
// no double arithmetic at run time. For T = double the results are bit-identical to the
// HAL's former double conversion (static_cast<double>(raw) * scale). A fixed-point scalar
// adds its specialisations here, and only here.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "flexarm/fw/fixed.hpp"
#include "flexarm/hal/units.hpp"

namespace flexarm::fw {

namespace raw_detail {
template <class T> constexpr void require_arithmetic() {
  static_assert(std::is_arithmetic_v<T>, "fw raw_units: add a specialisation for this scalar type");
}

/// Fixed point: raw * K in T's format, rounded to nearest (ties away), saturating with
/// the status flag. K (a compile-time constant) is held as a 31-bit integer K * 2^e, so
/// the product with a 31-bit raw value is an exact int64 (relative error of K < 2^-31).
struct Scale {
  std::int64_t raw;  ///< round(K * 2^e), 2^30 <= |raw| < 2^31
  int e;
};
constexpr Scale make_scale(double k) {  // used only to initialise constexpr constants
  double a = k < 0.0 ? -k : k;
  int e = 0;
  while (a >= 2147483648.0) {
    a /= 2.0;
    --e;
  }
  while (a < 1073741824.0) {
    a *= 2.0;
    ++e;
  }
  const auto t = static_cast<std::int64_t>(a);
  const std::int64_t r = (a - static_cast<double>(t)) >= 0.5 ? t + 1 : t;
  return {k < 0.0 ? -r : r, e};
}
constexpr double pow2(int e) {
  double r = 1.0;
  for (int i = 0; i < e; ++i) r *= 2.0;
  for (int i = 0; i < -e; ++i) r /= 2.0;
  return r;
}
/// static_cast<T>(n), the same bits (round to nearest), for T = float without the
/// library's int64 conversion (__aeabi_ul2f, ~25 instructions on the M4F): n < 2^32
/// converts from 32 bits; a larger n is shifted into 32 bits with the bits shifted out
/// ORed into the lowest (a sticky bit: rounding to float's 24-bit significand sees the
/// same guard bit, sticky bit and last bit), then scaled back by 2^shift (exact). Other
/// types (double: 53 bits, the sticky trick does not hold): the plain conversion.
template <class T> constexpr T to_float(std::uint64_t n) {
  if constexpr (std::is_same_v<T, float> && std::numeric_limits<float>::is_iec559) {
    const auto hi = static_cast<std::uint32_t>(n >> 32U);
    if (hi == 0) return static_cast<float>(static_cast<std::uint32_t>(n));
    const int shift = 32 - std::countl_zero(hi);  // 1..32: n >> shift < 2^32
    const std::uint64_t lost = n & ((std::uint64_t{1} << shift) - 1U);
    const auto v = static_cast<std::uint32_t>((n >> shift) | (lost != 0 ? 1U : 0U));
    const auto scale = std::bit_cast<float>(static_cast<std::uint32_t>(127 + shift) << 23U);  // 2^shift
    return static_cast<float>(v) * scale;
  } else {
    return static_cast<T>(n);
  }
}
template <class T> constexpr T scaled_fixed(std::int64_t raw, Scale k) {
  // value = raw * k.raw * 2^-k.e; T's raw = value * 2^-T::kExponent
  return T::from_raw(fx::detail::rescale(raw * k.raw, -k.e - T::kExponent));
}
}  // namespace raw_detail

/// Joint position (0x6064 encoder increments at the joint output) -> rad.
template <class T> constexpr T position_rad(std::int32_t counts) {
  if constexpr (fx::is_fixed_v<T>) {
    constexpr raw_detail::Scale kScale = raw_detail::make_scale(hal::units::kRadPerCount);
    return raw_detail::scaled_fixed<T>(counts, kScale);
  } else {
    raw_detail::require_arithmetic<T>();
    constexpr T kScale = static_cast<T>(hal::units::kRadPerCount);
    return static_cast<T>(counts) * kScale;
  }
}

/// Joint speed (0x2010, kVelocityCountsPerSecPerLsb counts/s per LSB) -> rad/s.
template <class T> constexpr T velocity_rad_s(std::int16_t lsb) {
  if constexpr (fx::is_fixed_v<T>) {
    constexpr raw_detail::Scale kScale = raw_detail::make_scale(hal::units::kRadPerSecPerLsb);
    return raw_detail::scaled_fixed<T>(lsb, kScale);
  } else {
    raw_detail::require_arithmetic<T>();
    constexpr T kScale = static_cast<T>(hal::units::kRadPerSecPerLsb);
    return static_cast<T>(lsb) * kScale;
  }
}

/// Base deflection (gauge 0x2100, kDeflectionNmPerLsb nm per LSB) -> m.
template <class T> constexpr T deflection_m(std::int32_t lsb) {
  if constexpr (fx::is_fixed_v<T>) {
    constexpr raw_detail::Scale kScale = raw_detail::make_scale(hal::units::kDeflectionMPerLsb);
    return raw_detail::scaled_fixed<T>(lsb, kScale);
  } else {
    raw_detail::require_arithmetic<T>();
    constexpr T kScale = static_cast<T>(hal::units::kDeflectionMPerLsb);
    return static_cast<T>(lsb) * kScale;
  }
}

/// Torque (0x6077 actual / 0x6071 target, per mille of 0x6076 rated torque) -> Nm.
template <class T> constexpr T torque_Nm(std::int16_t permille) {
  if constexpr (fx::is_fixed_v<T>) {
    constexpr raw_detail::Scale kScale = raw_detail::make_scale(hal::units::kTorqueNmPerLsb);
    return raw_detail::scaled_fixed<T>(permille, kScale);
  } else {
    raw_detail::require_arithmetic<T>();
    constexpr T kScale = static_cast<T>(hal::units::kTorqueNmPerLsb);
    return static_cast<T>(permille) * kScale;
  }
}

/// Nm -> 0x6071 target torque, per mille of the rated torque: rounded to nearest, ties
/// away from zero, saturated to the PDO's symmetric range [-32767, 32767]
/// (hal::units::kInt16Max; -32768 is reserved as invalid); not finite (NaN) -> 0.
/// Same arithmetic as the HAL's former torque_to_permille (and hal::units::
/// torque_to_permille, which the emulated drives use): division by the LSB, then the
/// +-0.5 offset and truncation.
template <class T> constexpr std::int16_t torque_permille(T tau_Nm) {
  if constexpr (fx::is_fixed_v<T>) {
    // tau / LSB in integer arithmetic (ties away), then the PDO's symmetric range.
    constexpr raw_detail::Scale kPerRawLsb =
        raw_detail::make_scale(raw_detail::pow2(T::kExponent) / hal::units::kTorqueNmPerLsb);
    const auto p = raw_detail::scaled_fixed<fx::Fixed<std::int64_t, 0>>(tau_Nm.raw(), kPerRawLsb).raw();
    if (p >= hal::units::kInt16Max) return hal::units::kInt16Max;
    if (p <= -hal::units::kInt16Max) return static_cast<std::int16_t>(-hal::units::kInt16Max);
    return static_cast<std::int16_t>(p);
  } else {
    raw_detail::require_arithmetic<T>();
    constexpr T kLsb = static_cast<T>(hal::units::kTorqueNmPerLsb);
    constexpr T kMax = static_cast<T>(hal::units::kInt16Max);
    const T x = tau_Nm / kLsb;
    // One test for the common case |x| < kMax (false for a NaN too); the same results as
    // the three tests NaN, x >= kMax, x <= -kMax (raw_units_test checks it).
    using std::fabs;
    if (!(fabs(x) < kMax)) {
      using std::isnan;
      if (isnan(x)) return 0;
      return x > T(0) ? hal::units::kInt16Max : static_cast<std::int16_t>(-hal::units::kInt16Max);
    }
    const T r = x < T(0) ? x - T(0.5) : x + T(0.5);
    return static_cast<std::int16_t>(r);
  }
}

/// Time since an instant of the HAL clock (hal::Clock::now_ns, the 1 ms SYNC grid) -> s.
template <class T> constexpr T time_s(std::uint64_t ns) {
  if constexpr (fx::is_fixed_v<T>) {
    // ns * 2^-E / 10^9 = (ns * 2^(-E - 9)) / 5^9, exact integer arithmetic, rounded.
    static_assert(T::kExponent <= -9, "time_s: a format finer than 2^-9 s");
    constexpr int kShift = -T::kExponent - 9;
    constexpr std::uint64_t kFive9 = 1953125;
    if (ns > (std::uint64_t{1} << (62 - kShift))) return T::from_raw(T::kRawMax + 1);  // saturates, flags
    // (n + 5^9 / 2) / 5^9 by the inline 64/32 division (fx::detail::div_64_32), not the
    // library's 64/64 one; a high word >= 5^9 means a quotient >= 2^32: it saturates the
    // same way (from_raw of a value beyond the format).
    const std::uint64_t n = (ns << kShift) + kFive9 / 2;
    const auto hi = static_cast<std::uint32_t>(n >> 32);
    if (hi >= kFive9) return T::from_raw(T::kRawMax + 1);
    std::uint32_t rem = 0;
    return T::from_raw(
        static_cast<std::int64_t>(fx::detail::div_64_32(hi, static_cast<std::uint32_t>(n), kFive9, rem)));
  } else {
    raw_detail::require_arithmetic<T>();
    return raw_detail::to_float<T>(ns) * static_cast<T>(1e-9);
  }
}

}  // namespace flexarm::fw
