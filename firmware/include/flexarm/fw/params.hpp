// Every physical constant, gain and threshold of the controller, with its source.
// Two shipped profiles: paper() (every value as printed in Hara et al., Table I and
// Section IV.C) and robust() (the default: the smallest documented set of changes that
// lets all four runs of Section IV.C complete). docs/interpretation.md justifies each.
#pragma once

#include <array>
#include <cstdint>

#include "flexarm/fw/fold_plan.hpp"
#include "flexarm/fw/quantity.hpp"
#include "flexarm/fw/types.hpp"

namespace flexarm::fw {

/// Table I, read as in docs/interpretation.md section "Table I": link j is a rod of mass
/// m(2j-1) with its CoM at l_gj from joint j plus a point mass m(2j) at its distal end;
/// I_j is the total inertia of link j (rod + distal mass) about joint j.
template <class S> struct ArmParams {
  Mass_kg<S> base_mass_kg = Mass_kg<S>(0.4);                                                          // m_b, Table I
  Stiffness_N_m<S> base_stiffness_N_m = Stiffness_N_m<S>(191.0);                                      // k_b, Table I
  Damping_Ns_m<S> base_damping_Ns_m = Damping_Ns_m<S>(0.33);                                          // d_b, Table I
  std::array<Mass_kg<S>, 3> rod_mass_kg{Mass_kg<S>(0.025), Mass_kg<S>(0.025), Mass_kg<S>(0.025)};     // m1, m3, m5
  std::array<Mass_kg<S>, 3> distal_mass_kg{Mass_kg<S>(0.285), Mass_kg<S>(0.285), Mass_kg<S>(0.095)};  // m2, m4, m6
  std::array<Position_m<S>, 3> length_m{Position_m<S>(0.1), Position_m<S>(0.1), Position_m<S>(0.1)};  // l1..l3
  std::array<Position_m<S>, 3> rod_com_m{Position_m<S>(0.05), Position_m<S>(0.05), Position_m<S>(0.05)};  // lg1..lg3
  std::array<Inertia_kgm2<S>, 3> inertia_about_joint_kgm2{Inertia_kgm2<S>(0.0135), Inertia_kgm2<S>(0.0135),
                                                          Inertia_kgm2<S>(0.00307)};  // I1..I3
  std::array<JointDamping_Nms_rad<S>, 3> joint_damping_Nms_rad{
      JointDamping_Nms_rad<S>(0.05), JointDamping_Nms_rad<S>(0.05), JointDamping_Nms_rad<S>(0.05)};  // D_m, Sec. IV.C
};

/// Which of the paper's strategies runs inside the singularity neighbourhood.
enum class Strategy : std::uint8_t {
  kVibrationSuppressionOn = 0,   ///< Fig. 3: beta = 1/det A kept everywhere
  kVibrationSuppressionOff = 1,  ///< Figs. 4, 6: beta = 0 inside the neighbourhood
  kMomentumConservation = 2,     ///< Fig. 7: eq. (18) + reparameterisation inside
};

/// How the held CoM speed v_cx_bar of the momentum-conservation phase is chosen.
enum class HoldSpeed : std::uint8_t {
  kSampled = 0,  ///< paper: v_cx_bar = v_cx(t_in)
  kPassage = 1,  ///< sized from the tip/CoM speed ratio at the fold and the planned tip speed
};

/// What the CoM speed reference does after the neighbourhood exit when the CoM
/// anticipation (com_anticipation > 0, momentum strategy) is on.
enum class AfterExit : std::uint8_t {
  kRelease = 0,     ///< ramp from v_cx(t_out) to 0 over release_ramp, then the bleed k_l
  kAnticipate = 1,  ///< extension: keep v_cx^ref = c gamma(q) v_ex^d(t) (release_ramp unused)
};

/// Where eq. (12)'s base acceleration comes from.
enum class BaseAccelSource : std::uint8_t {
  kModel = 0,     ///< closed form of the algebraic loop (base dynamics + imposed force)
  kMeasured = 1,  ///< the measurement's estimate, used as is
};

/// Controller gains, thresholds and limits. Values are the robust() profile; paper()
/// overrides what the paper prints differently.
/// Joint torque limit, Nm: the one source of ControlParams::torque_limit_Nm (exceeded ->
/// fault) and of the drives' 0x6072 max torque (StartupParams, written at start-up).
/// Inside the CAN torque range +-0.32767 Nm (hal/units.hpp); 7.5x the largest measured
/// peak joint torque of the four runs (40 mNm, docs/can-protocol.md).
inline constexpr double kTorqueLimit_Nm = 0.3;

template <class S> struct ControlParams {
  // Eq. (14): tip feedback. Sec. IV.C: K_d = diag(2, 2) x 10^2 1/s, K_p = diag(2, 2) x 10^4 1/s^2.
  Gain_1_s<S> kd_x_1_s = Gain_1_s<S>(200.0);
  Gain_1_s<S> kd_y_1_s = Gain_1_s<S>(200.0);
  Gain_1_s2<S> kp_x_1_s2 = Gain_1_s2<S>(2.0e4);
  Gain_1_s2<S> kp_y_1_s2 = Gain_1_s2<S>(2.0e4);
  // Eq. (11)/(16): momentum feedback gain k_m = 2.0 x 10^2 1/s, Sec. IV.C.
  Gain_1_s<S> km_1_s = Gain_1_s<S>(200.0);
  // Injected base damping g_b = 10 Ns/m, Sec. IV.C.
  Damping_Ns_m<S> gb_Ns_m = Damping_Ns_m<S>(10.0);
  // Coupling-momentum feedback under vibration suppression (robust only):
  // w_m^r = g_b v_b + m_tot (vdot_cx^ref + k_l (v_cx^ref - v_cx)); v_cx^ref = 0 except
  // during the ramps below, so by default it bleeds residual momentum. 0 in the paper.
  Gain_1_s<S> momentum_bleed_1_s = Gain_1_s<S>(1.0);
  // Neighbourhood entry: |base acceleration| >= a_max (paper: 0.2 m/s^2), or (robust
  // backup) |beta| >= beta_entry. beta_entry = 0 disables the backup test.
  BaseAccel_m_s2<S> entry_base_accel_m_s2 = BaseAccel_m_s2<S>(0.01);
  Beta_inv_kgm3<S> entry_beta_inv_kgm3 = Beta_inv_kgm3<S>(3.0e4);
  // Neighbourhood exit: |beta| <= beta_exit once |beta| exceeded it inside. Paper prints
  // d_max = 1.5e3 on det(A A^T), never reachable; robust exits at |det A| >= 3.3e-5
  // (docs/interpretation.md, "exit threshold").
  Beta_inv_kgm3<S> exit_beta_inv_kgm3 = Beta_inv_kgm3<S>(3.0e4);
  // |beta| bound (robust): beta = det A / (det A^2 + lambda^2), lambda = 1/(2 beta_max),
  // smooth through det A = 0 (vibration_suppression_beta). 1/det A unbounded explodes at
  // the crossing. 0: beta = 1/det A (paper).
  Beta_inv_kgm3<S> beta_max_inv_kgm3 = Beta_inv_kgm3<S>(3.0e4);
  // How many neighbourhoods one run may enter (paths longer than ~35 mm meet several
  // folds; docs/results.md). Stored as a scalar so every parameter has one type.
  Count_1<S> max_entries = Count_1<S>(1);
  // No entry test before this time (start-up transient), s.
  Time_s<S> entry_guard_s = Time_s<S>(0.1);
  // Momentum conservation: held CoM speed choice and its smooth ramp (robust).
  HoldSpeed hold_speed = HoldSpeed::kSampled;
  Ratio_1<S> hold_speed_gain = Ratio_1<S>(1.0);  // scales the passage speed
  // Smooth (quintic) ramp of the CoM speed to v_cx_bar, s; 0: step through k_m (paper).
  Time_s<S> hold_ramp_s = Time_s<S>(0.5);
  // Anticipation (robust, momentum strategy only): outside the neighbourhood the CoM
  // speed reference is v_cx^ref = c * gamma(q) * v_ex^d(t), gamma = (h_bm J_e^+)_x / m_tot
  // (the CoM/tip speed ratio of motion without self-motion, which is the only ratio
  // possible at the fold). The CoM then already moves consistently when the
  // neighbourhood is entered, and the base sees only the smooth force
  // m_tot d/dt(v_cx^ref). 0 disables (paper: v_cx^ref = 0 outside).
  Ratio_1<S> com_anticipation_gain = Ratio_1<S>(0.3);
  // With anticipation on, after the exit: release (the ramp below; the paper's method has
  // no anticipation, so it always releases) or keep anticipating (the extension as tuned:
  // fig7-com, docs/interpretation.md 2.9). Without anticipation the ramp below applies.
  AfterExit anticipation_after_exit = AfterExit::kAnticipate;
  // After exit, ramp the CoM speed reference from v_cx(t_out) to 0 over this time, s;
  // 0: plain bleed through k_l.
  Time_s<S> release_ramp_s = Time_s<S>(1.5);
  // Re-plan after exit: minimum duration of the quintic from the exit state to rest, s.
  Time_s<S> replan_min_s = Time_s<S>(1.0);
  BaseAccelSource base_accel_source = BaseAccelSource::kModel;
  // Safety limits: exceeded -> fault, zero torque.
  Torque_Nm<S> torque_limit_Nm = Torque_Nm<S>(kTorqueLimit_Nm);
  // Inside the CAN velocity range +-3.14 rad/s (0x2010, 16 counts/s per LSB, hal units), so
  // a saturated reading still trips it; 5x the largest measured peak joint speed 0.59 rad/s.
  Rate_rad_s<S> joint_speed_limit_rad_s = Rate_rad_s<S>(3.0);
  Deflection_m<S> base_deflection_limit_m = Deflection_m<S>(0.05);
};

/// A run of Section IV.C: the straight path parallel to x, heading in -x.
template <class S> struct ScenarioParams {
  Strategy strategy = Strategy::kMomentumConservation;
  Vec3<Angle_rad<S>> q0_rad{Angle_rad<S>(0.0), Angle_rad<S>(0.349065850398865915),
                            Angle_rad<S>(0.349065850398865915)};  // [0 20 20] deg
  Position_m<S> path_length_m = Position_m<S>(0.028);             // not given by the paper; docs/interpretation.md
  Time_s<S> duration_s = Time_s<S>(3.5);                          // 9 s (Figs. 3, 4) or 3.5 s (Figs. 6, 7)
  // Per-fold neighbourhoods and anticipation gains for this path (fold_plan.hpp), set by
  // the fold planner before the motion; folds = 0 (default): no plan.
  FoldPlan<S> fold_plan{};
};

template <class S> constexpr ControlParams<S> robust_profile() { return ControlParams<S>{}; }

template <class S> constexpr ControlParams<S> paper_profile() {
  ControlParams<S> p{};
  p.momentum_bleed_1_s = Gain_1_s<S>(0.0);
  p.entry_base_accel_m_s2 = BaseAccel_m_s2<S>(0.2);  // a_max, Sec. IV.C
  p.entry_beta_inv_kgm3 = Beta_inv_kgm3<S>(0.0);     // no backup test
  p.exit_beta_inv_kgm3 = Beta_inv_kgm3<S>(1.5e3);    // d_max as printed, read on |beta|
  p.beta_max_inv_kgm3 = Beta_inv_kgm3<S>(0.0);       // unclamped
  p.hold_speed = HoldSpeed::kSampled;                // v_cx_bar = v_cx(t_in)
  p.hold_ramp_s = Time_s<S>(0.0);
  p.com_anticipation_gain = Ratio_1<S>(0.0);
  p.release_ramp_s = Time_s<S>(0.0);
  p.anticipation_after_exit = AfterExit::kRelease;
  return p;
}

/// Visits every tunable parameter with its name, unit and valid range, so host tools
/// can set them by name (--set name=value) and reject unknown names and bad values.
/// f(name, Q& value, lo, hi, unit) for scalars (each value has its own quantity type); enums are visited as integers via
/// visit_enum_params.
template <class S, class F> constexpr void visit_params(ControlParams<S>& p, F&& f) {
  f("kd_x", p.kd_x_1_s, 0.0, 1e4, "1/s");
  f("kd_y", p.kd_y_1_s, 0.0, 1e4, "1/s");
  f("kp_x", p.kp_x_1_s2, 0.0, 1e7, "1/s^2");
  f("kp_y", p.kp_y_1_s2, 0.0, 1e7, "1/s^2");
  f("km", p.km_1_s, 0.0, 1e4, "1/s");
  f("gb", p.gb_Ns_m, 0.0, 1e3, "Ns/m");
  f("momentum_bleed", p.momentum_bleed_1_s, 0.0, 100.0, "1/s");
  f("entry_base_accel", p.entry_base_accel_m_s2, 0.0, 100.0, "m/s^2");
  f("entry_beta", p.entry_beta_inv_kgm3, 0.0, 1e9, "1/(kg m^3)");
  f("exit_beta", p.exit_beta_inv_kgm3, 0.0, 1e9, "1/(kg m^3)");
  f("beta_max", p.beta_max_inv_kgm3, 0.0, 1e12, "1/(kg m^3)");
  f("entry_guard", p.entry_guard_s, 0.0, 100.0, "s");
  f("max_entries", p.max_entries, 1.0, 100.0, "count");
  f("hold_speed_gain", p.hold_speed_gain, 0.0, 10.0, "1");
  f("hold_ramp", p.hold_ramp_s, 0.0, 10.0, "s");
  f("com_anticipation", p.com_anticipation_gain, 0.0, 10.0, "1");
  f("release_ramp", p.release_ramp_s, 0.0, 100.0, "s");
  f("replan_min", p.replan_min_s, 0.0, 100.0, "s");
  f("torque_limit", p.torque_limit_Nm, 0.0, 1e3, "Nm");
  f("joint_speed_limit", p.joint_speed_limit_rad_s, 0.0, 1e3, "rad/s");
  f("base_deflection_limit", p.base_deflection_limit_m, 0.0, 10.0, "m");
}

/// Enum-valued parameters: f(name, int value, lo, hi) -> the caller writes back.
template <class S, class F> constexpr void visit_enum_params(ControlParams<S>& p, F&& f) {
  auto hs = static_cast<int>(p.hold_speed);
  f("hold_speed", hs, 0, 1, "0 sampled (paper), 1 passage");
  p.hold_speed = static_cast<HoldSpeed>(hs);
  auto bas = static_cast<int>(p.base_accel_source);
  f("base_accel_source", bas, 0, 1, "0 model closed form, 1 measured");
  p.base_accel_source = static_cast<BaseAccelSource>(bas);
  auto ae = static_cast<int>(p.anticipation_after_exit);
  f("anticipation_after_exit", ae, 0, 1, "0 release, 1 anticipate");
  p.anticipation_after_exit = static_cast<AfterExit>(ae);
}

}  // namespace flexarm::fw
