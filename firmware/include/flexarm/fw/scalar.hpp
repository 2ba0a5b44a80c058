// The one place where a controller scalar S meets double: host tools (flexarm-sim,
// flexarm-ctl, tests) hand the controller double values (plant state, parameters) and
// read its outputs back as double through this pair of functions. For arithmetic types
// both are a static_cast (so S = double is the identity, bit for bit); a fixed-point
// scalar adds its own overloads here.
#pragma once

#include <type_traits>

namespace flexarm::fw {

/// double -> T (T = the controller scalar).
template <class T>
constexpr T from_double(double v) {
  static_assert(std::is_arithmetic_v<T>, "fw::from_double: add an overload for this scalar type");
  return static_cast<T>(v);
}

/// S -> double.
template <class S>
constexpr double to_double(S v) {
  static_assert(std::is_arithmetic_v<S>, "fw::to_double: add an overload for this scalar type");
  return static_cast<double>(v);
}

}  // namespace flexarm::fw
