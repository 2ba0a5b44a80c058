// When a run stops: the one test that flexarm-sim's loop, flexarm-ctl's loop and the
// lock-step runner (board images, flexarm-trace-replay) share.
#pragma once

#include <algorithm>

#include "flexarm/fw/scalar.hpp"
#include "flexarm/fw/trajectory.hpp"

namespace flexarm::fw {

/// The motion ends at max(scenario duration, end of the latest re-plan); the run stops at
/// the first cycle whose time t_s is more than hold_s after that. Half a period of margin
/// keeps a grid time that equals the end (up to rounding) on the running side. In double
/// for every scalar, so float and double runs stop at the same cycle (the fixed-point
/// family has an exact integer form in LockstepRunner).
template <class S>
bool hold_is_over(double t_s, double scenario_duration_s, const Quintic<S>& plan, double hold_s, double period_s) {
  const double motion_end = std::max(scenario_duration_s, to_double(plan.t0_s) + to_double(plan.duration_s));
  return t_s > motion_end + hold_s + 0.5 * period_s;
}

}  // namespace flexarm::fw
