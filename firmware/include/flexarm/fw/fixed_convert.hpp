// Host-side conversions between double and fx::Fixed, for tools and tests (parameters
// from the command line, measurements from the double plant, outputs to CSV). They use
// floating point at run time, so the fixed-point firmware image does not call them: its
// constants are consteval literals and its inputs are raw CAN integers (raw_units.hpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>

#include "flexarm/fw/fixed.hpp"

namespace flexarm::fx {

template <class R, int E> double to_double(Fixed<R, E> x) { return std::ldexp(static_cast<double>(x.raw()), E); }

/// Round to nearest (ties away from zero), saturating; NaN gives 0. Both set the status
/// flag overflow, as the arithmetic does.
template <class F> F from_double(double v) {
  static_assert(std::is_same_v<typename F::rep_type, std::int32_t>, "from_double: a stored (int32) format");
  const double scaled = std::ldexp(v, -F::kExponent);
  if (std::isnan(scaled)) {
    detail::flag_overflow();
    return F::from_raw(0);
  }
  const double lim = static_cast<double>(F::kRawMax);
  if (scaled > lim) return F::from_raw(F::kRawMax + 1);  // saturates and flags
  if (scaled < -lim) return F::from_raw(-F::kRawMax - 1);
  return F::from_raw(static_cast<std::int64_t>(std::round(scaled)));  // std::round: ties away
}

/// True if v is inside F's range (no saturation on conversion).
template <class F> bool representable(double v) {
  const double scaled = std::ldexp(v, -F::kExponent);
  const double lim = static_cast<double>(F::kRawMax);
  return std::isfinite(scaled) && scaled <= lim + 0.5 && scaled >= -lim - 0.5;
}

}  // namespace flexarm::fx
