// Per-fold neighbourhood plan (docs/interpretation.md 3.5): a path that meets several
// folds (det A = 0) gets one neighbourhood per fold and its own CoM-speed anticipation
// gain c_k on the approach to each fold. The plan is chosen before the motion by a
// planner that simulates the path with the controller's own model
// (tools/simlib fold_planner.hpp); the controller only reads it. folds = 0 (the default)
// is no plan: max_entries and com_anticipation act exactly as before.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "flexarm/fw/quantity.hpp"
#include "flexarm/fw/trajectory.hpp"

namespace flexarm::fw {

/// Most folds one plan can hold. The path family 16-200 mm meets at most 5 sign
/// changes of det A along the vs_off runs (docs/results.md); 8 leaves room.
inline constexpr std::size_t kMaxPlannedFolds = 8;

template <class S> struct FoldPlan {
  /// Planned folds, one neighbourhood each; 0: no plan.
  std::uint32_t folds = 0;
  /// anticipation[k], k < folds: c on the approach to fold k (before its entry, after
  /// the previous exit); anticipation[folds]: c after the last fold (0: release to rest).
  std::array<Ratio_1<S>, kMaxPlannedFolds + 1> anticipation{};
};

template <class S> constexpr bool fold_plan_active(const FoldPlan<S>& plan) { return plan.folds != 0U; }

/// May the neighbourhood be entered (besides the guard time and the entry thresholds)?
/// No plan: fewer than max_entries entries so far. With a plan: fewer entries than
/// planned folds, and det A heading for zero (|det A| falling since the last cycle), so
/// that the cycle after an exit, where |det A| is still near the threshold but growing,
/// does not re-enter.
template <class S>
constexpr bool fold_entry_allowed(const FoldPlan<S>& plan, std::uint32_t entries, Count_1<S> max_entries,
                                  DetA_kgm3<S> det_a, DetA_kgm3<S> prev_det_a) {
  if (!fold_plan_active(plan)) return Count_1<S>(entries) < max_entries;
  return entries < plan.folds && math::abs(det_a) < math::abs(prev_det_a);
}

/// The anticipation gain outside the neighbourhood after `entries` entries.
template <class S>
constexpr Ratio_1<S> fold_anticipation_gain(const FoldPlan<S>& plan, std::uint32_t entries, Ratio_1<S> default_c) {
  if (!fold_plan_active(plan)) return default_c;
  const std::uint32_t k = entries < plan.folds ? entries : plan.folds;
  return plan.anticipation[k < kMaxPlannedFolds ? k : kMaxPlannedFolds];
}

/// CoM-speed reference outside the neighbourhood under a plan: the anticipation target
/// gamma_c * v_ex^d (gamma_c = c_k gamma(q)) plus a blend that starts at each exit at
/// v_cx(t_out) - target and ramps to 0 over ramp_s, so the reference is continuous at
/// the exit (a step in it would be a step m_tot k_l dv in the base force). blend_pending
/// is set by the exit; the first cycle outside starts the blend.
template <class S>
constexpr void fold_speed_reference(SpeedRamp<S>& blend, bool& blend_pending, Ratio_1<S> gamma_c,
                                    TipVelocity_m_s<S> v_ex_d, TipAccel_m_s2<S> a_ex_d, ComSpeed_m_s<S> vcx,
                                    Time_s<S> t_s, Time_s<S> ramp_s, ComSpeed_m_s<S>& vref, TipAccel_m_s2<S>& vff) {
  using CS = ComSpeed_m_s<S>;
  using TA = TipAccel_m_s2<S>;
  const CS target = CS(gamma_c * v_ex_d);
  if (blend_pending) {
    blend = {t_s, ramp_s, CS(vcx - target), CS(0)};
    blend_pending = false;
  }
  evaluate(blend, t_s, vref, vff);
  vref = CS(vref + target);
  vff = TA(vff + TA(gamma_c * a_ex_d));
}

}  // namespace flexarm::fw
