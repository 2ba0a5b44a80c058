// Run-time conversions between SI doubles and the bus integers, for the host side: the
// plant's emulated drives and gauge (plant_sim/nodes), test fakes and tools. The
// firmware does not use them: it gets the raw integers from the HAL and converts them to
// its scalar in firmware/include/flexarm/fw/raw_units.hpp. Scales: units.hpp.
#pragma once

#include <cstdint>

#include "flexarm/hal/units.hpp"

namespace flexarm::hal::units {

/// Result of an SI -> integer conversion: saturated is set if the value was clamped (or
/// was not finite, in which case raw is 0).
template <class T> struct Quantized {
  T raw = 0;
  bool saturated = false;
};

Quantized<std::int16_t> torque_to_permille(double torque_Nm);
constexpr double permille_to_torque_Nm(std::int16_t p) { return static_cast<double>(p) * kTorqueNmPerLsb; }
Quantized<std::int32_t> rad_to_counts(double position_rad);
constexpr double counts_to_rad(std::int32_t c) { return static_cast<double>(c) * kRadPerCount; }
Quantized<std::int16_t> rad_s_to_velocity_lsb(double velocity_rad_s);
constexpr double velocity_lsb_to_rad_s(std::int16_t v) { return static_cast<double>(v) * kRadPerSecPerLsb; }
Quantized<std::int32_t> m_to_deflection_lsb(double deflection_m);  ///< NaN, +-inf: kInt32Invalid
constexpr double deflection_lsb_to_m(std::int32_t d) { return static_cast<double>(d) * kDeflectionMPerLsb; }

}  // namespace flexarm::hal::units
