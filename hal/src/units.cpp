#include "flexarm/hal/units_si.hpp"

namespace flexarm::hal::units {

namespace {
/// Round-to-nearest with saturation to [lo, hi]; NaN -> 0, saturated.
template <class T> Quantized<T> quantize(double value, double per_lsb, double lo, double hi) {
  const double x = value / per_lsb;
  if (!(x == x)) return {T{0}, true};  // NaN (no <cmath> classification needed)
  // Values that round to the end of the range are not "saturated".
  if (x >= hi) return {static_cast<T>(hi), x >= hi + 0.5};
  if (x <= lo) return {static_cast<T>(lo), x <= lo - 0.5};
  const double r = x < 0.0 ? x - 0.5 : x + 0.5;
  return {static_cast<T>(r), false};  // truncation of +-0.5 offset = round half away
}
}  // namespace

Quantized<std::int16_t> torque_to_permille(double torque_Nm) {
  return quantize<std::int16_t>(torque_Nm, kTorqueNmPerLsb, -32767.0, 32767.0);
}
Quantized<std::int32_t> rad_to_counts(double position_rad) {
  return quantize<std::int32_t>(position_rad, kRadPerCount, -2147483647.0, 2147483647.0);
}
Quantized<std::int16_t> rad_s_to_velocity_lsb(double velocity_rad_s) {
  return quantize<std::int16_t>(velocity_rad_s, kRadPerSecPerLsb, -32767.0, 32767.0);
}
Quantized<std::int32_t> m_to_deflection_lsb(double deflection_m) {
  // NaN or +-inf (x - x is NaN for both): no reading, not a plausible value such as 0.
  if (!(deflection_m - deflection_m == 0.0)) return {kInt32Invalid, true};
  return quantize<std::int32_t>(deflection_m, kDeflectionMPerLsb, -2147483647.0, 2147483647.0);
}

}  // namespace flexarm::hal::units
