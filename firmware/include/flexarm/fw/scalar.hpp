// The one place where a controller scalar S meets double: host tools (flexarm-sim,
// flexarm-ctl, tests) hand the controller double values (plant state, parameters) and
// read its outputs back as double through this pair of functions. For arithmetic types
// both are a static_cast (so S = double is the identity, bit for bit); fixed-point
// quantities go through fx::from_double / fx::to_double (fixed_convert.hpp).
#pragma once

#include <type_traits>

#include "flexarm/fw/fixed_convert.hpp"

namespace flexarm::fw {

/// double -> T (T = a quantity type of the controller scalar family).
template <class T> T from_double(double v) {
  if constexpr (fx::is_fixed_v<T>) {
    return fx::from_double<T>(v);  // round to nearest, ties away; saturates with the status flag
  } else {
    return static_cast<T>(v);  // arithmetic types; host instrumentation types construct from double
  }
}

/// S -> double.
template <class S> double to_double(S v) {
  if constexpr (fx::is_fixed_v<S>) {
    return fx::to_double(v);
  } else {
    return static_cast<double>(v);
  }
}

}  // namespace flexarm::fw
