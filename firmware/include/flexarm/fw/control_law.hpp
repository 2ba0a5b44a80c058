// THE CONTROL LAW (Hara et al., eqs. (12)-(18)). One pure step function:
//   measurement + time in -> joint torques + status out.
// No I/O, no clock reads, no globals; all memory is the caller's ControllerState.
//
// Outside the singularity neighbourhood (and everywhere for Strategy::kVibrationSuppressionOn):
//   qdd_r = J_e^+ (vdot_e^r - Jdot_e qdot - vdot_b) + beta n,            eq. (13)
//   vdot_e^r = vdot_e^d + K_d (v_e^d - v_e) + K_p (x_e^d - x_e),         eq. (14)
//   n = k (w_m^r - hdot_bm qdot - h_bm J_e^+ u),  k spans ker J_e        (docs: "null vector")
//   w_m^r = g_b v_b + m_tot (vdot_cx^ref + k_l (v_cx^ref - v_cx))        eq. (11) + bleed
// Inside, Strategy::kVibrationSuppressionOff: beta = 0.
// Inside, Strategy::kMomentumConservation:                               eqs. (15)-(18)
//   qdd_r = J^+ ([vdot_ey^r; vdot_cx^r] - Jdot qdot),  J = [J_ey; h_bm / m_tot]
//   vdot_cx^r = vdot_cx^ref + k_m (v_cx^ref - v_cx), tip x free: s = s(x_ex).
// v_cx^ref(t) is 0, or a smooth ramp: to v_cx_bar before/at entry, back to 0 after exit.
// Torque, eq. (12): tau = H_m qdd_r + h_bm^T vdot_bx + D_m qdot + c_m, where vdot_bx is
// either the measured base acceleration or the closed form of the algebraic loop
// H_b vdot_bx + d_b v_b + k_b x_b + h_bm qdd_r + hdot_bm qdot = 0 (qdd_r affine in vdot_bx).
#pragma once

#include <cstdint>
#include <type_traits>

#include "flexarm/fw/model.hpp"
#include "flexarm/fw/params.hpp"
#include "flexarm/fw/quantity.hpp"
#include "flexarm/fw/trajectory.hpp"
#include "flexarm/fw/types.hpp"

namespace flexarm::fw {

/// Measured (or estimated) state handed to the control law each cycle.
template <class S> struct Measurement {
  Vec3<Angle_rad<S>> q_rad = Vec3<Angle_rad<S>>::Zero();
  Vec3<Rate_rad_s<S>> qd_rad_s = Vec3<Rate_rad_s<S>>::Zero();
  Deflection_m<S> base_deflection_m = Deflection_m<S>(0);
  BaseVelocity_m_s<S> base_velocity_m_s = BaseVelocity_m_s<S>(0);
  BaseAccel_m_s2<S> base_accel_m_s2 = BaseAccel_m_s2<S>(0);  ///< used by the entry test (and eq. (12) if kMeasured)
};

enum class Mode : std::uint8_t {
  kVibrationSuppression = 0,  ///< outside the neighbourhood: eq. (13), beta ~ 1/det A
  kNeighbourhood = 1,         ///< inside: strategy-dependent
  kFault = 2,                 ///< latched; torque is zero
};

enum class Fault : std::uint8_t {
  kNone = 0,
  kNonFiniteInput,
  kJointSpeedLimit,
  kBaseDeflectionLimit,
  kTorqueLimit,
  kKinematicSingularity,
  kAlgebraicLoopSingular,
  kNonFiniteOutput,
  kArithmeticOverflow,  ///< fixed point: a result saturated (fx::Status)
};

constexpr const char* fault_message(Fault f) {
  switch (f) {
    case Fault::kNone: return "none";
    case Fault::kNonFiniteInput: return "measurement is not finite";
    case Fault::kJointSpeedLimit: return "joint speed limit exceeded";
    case Fault::kBaseDeflectionLimit: return "base deflection limit exceeded";
    case Fault::kTorqueLimit: return "torque limit exceeded";
    case Fault::kKinematicSingularity: return "kinematic singularity (J_e J_e^T singular)";
    case Fault::kAlgebraicLoopSingular: return "base-acceleration loop singular";
    case Fault::kNonFiniteOutput: return "computed torque is not finite";
    case Fault::kArithmeticOverflow: return "fixed-point overflow (a quantity saturated)";
  }
  return "unknown";
}

/// Status flags (bit set).
namespace flag {
inline constexpr std::uint32_t kEnteredOnAccel = 1U << 0;  ///< entry test fired on |a_b|
inline constexpr std::uint32_t kEnteredOnBeta = 1U << 1;   ///< entry test fired on |beta|
inline constexpr std::uint32_t kExitArmed = 1U << 2;       ///< |beta| passed exit threshold inside
inline constexpr std::uint32_t kReplanned = 1U << 3;       ///< trajectory re-planned at exit
inline constexpr std::uint32_t kMotionDone = 1U << 4;      ///< planned motion finished
inline constexpr std::uint32_t kBetaLimited = 1U << 5;     ///< beta regularised (|1/det A| > beta_max)
}  // namespace flag

/// Everything the control law remembers between cycles.
template <class S> struct ControllerState {
  ScenarioParams<S> scenario{};
  LinePath<S> path{};
  Quintic<S> plan{};                    ///< active time scaling (original, then re-planned)
  Time_s<S> plan_end_s = Time_s<S>(0);  ///< end time of the original plan
  Mode mode = Mode::kVibrationSuppression;
  Fault fault = Fault::kNone;
  std::uint32_t flags = 0;
  Time_s<S> t_in_s = Time_s<S>(-1);
  Time_s<S> t_out_s = Time_s<S>(-1);
  ComSpeed_m_s<S> vcx_hold_m_s = ComSpeed_m_s<S>(0);  ///< v_cx_bar
  SpeedRamp<S> com_ref{};                             ///< CoM speed reference v_cx^ref(t) (0 unless a ramp is set)
  Vec2<TipAccel_m_s2<S>> last_tip_accel_m_s2 = Vec2<TipAccel_m_s2<S>>::Zero();
  std::uint32_t entries = 0;
  // Fold plan only (scenario.fold_plan, fold_plan.hpp): det A of the previous cycle and
  // the blend of the CoM-speed reference that starts at each exit.
  DetA_kgm3<S> prev_det_a = DetA_kgm3<S>(0);
  bool fold_blend_pending = false;
  // Fixed point: regularisation_lambda(lambda_beta_max), made when beta_max changes.
  Beta_inv_kgm3<S> lambda_beta_max = Beta_inv_kgm3<S>(0);
  DetA_kgm3<S> lambda = DetA_kgm3<S>(0);
};

/// Output of one step: torques and everything the paper's figures plot.
template <class S> struct ControlOutput {
  Vec3<Torque_Nm<S>> tau_Nm = Vec3<Torque_Nm<S>>::Zero();
  Mode mode = Mode::kVibrationSuppression;
  Fault fault = Fault::kNone;
  std::uint32_t flags = 0;
  DetA_kgm3<S> det_a = DetA_kgm3<S>(0);
  Beta_inv_kgm3<S> beta = Beta_inv_kgm3<S>(0);
  ComSpeed_m_s<S> com_speed_m_s = ComSpeed_m_s<S>(0);  ///< v_cx relative to the base (l_m / m_tot)
  BaseAccel_m_s2<S> base_accel_used_m_s2 = BaseAccel_m_s2<S>(0);
  Vec2<Position_m<S>> tip_m = Vec2<Position_m<S>>::Zero();  ///< absolute tip position
  Vec2<TipVelocity_m_s<S>> tip_v_m_s = Vec2<TipVelocity_m_s<S>>::Zero();
  Vec2<Position_m<S>> tip_desired_m = Vec2<Position_m<S>>::Zero();
  PathParam_1<S> s = PathParam_1<S>(0);
  Vec3<JointAccel_rad_s2<S>> qdd_ref_rad_s2 = Vec3<JointAccel_rad_s2<S>>::Zero();
};

/// The part of the initialisation that needs no measurement: the scenario, the original
/// plan s(t) (quintic 0 -> 1 over the scenario's duration) and its end. A platform may run
/// it ahead of the first running cycle (fw::BasicCycle does, at enable()); control_start
/// completes the state there.
template <class S> ControllerState<S> control_prepare(const ScenarioParams<S>& sc) {
  ControllerState<S> st{};
  st.scenario = sc;
  st.path.length_m = sc.path_length_m;
  st.plan = quintic_to_rest<S>(Time_s<S>(0), sc.duration_s, PathParam_1<S>(0), PathRate_1_s<S>(0), PathAccel_1_s2<S>(0),
                               PathParam_1<S>(1));
  st.plan_end_s = sc.duration_s;
  return st;
}
/// The first measurement's part, on a control_prepare'd state: the path starts at the
/// current tip. tip_rel_m: the tip relative to joint 1 at m0's joint angles (tip_position,
/// or the cycle's ModelTerms::tip_m, which has the same bits: model_test checks it).
template <class S>
void control_start(ControllerState<S>& st, const Measurement<S>& m0, const Vec2<Position_m<S>>& tip_rel_m) {
  using P = Position_m<S>;
  st.path.start_m = (tip_rel_m + Vec2<P>(P(m0.base_deflection_m), P(0))).template cast<P>();
}
/// Initialise at t = 0 from the first measurement: control_prepare, then control_start.
template <class S>
ControllerState<S> control_init(const ScenarioParams<S>& sc, const Measurement<S>& m0,
                                const Vec2<Position_m<S>>& tip_rel_m) {
  ControllerState<S> st = control_prepare(sc);
  control_start(st, m0, tip_rel_m);
  return st;
}
/// control_init with the tip computed here (tip_position at m0's joint angles).
template <class S>
ControllerState<S> control_init(const ArmParams<S>& arm, const ScenarioParams<S>& sc, const Measurement<S>& m0) {
  return control_init(sc, m0, tip_position(arm, m0.q_rad));
}

/// 1 / det A for the neighbourhood thresholds, 0 at det A = 0. Fixed point: clamped to
/// the Beta format's range without flagging (every threshold lies well inside it, so the
/// comparisons are exact); it never enters the torque.
template <class S> constexpr InvDetA_inv_kgm3<S> inverse_det_a(DetA_kgm3<S> det_a) {
  using B = InvDetA_inv_kgm3<S>;
  if (det_a == DetA_kgm3<S>(0)) return B(0);
  if constexpr (kIsFixed<S>) {
    const fx::Status saved = fx::status();
    const B r = fx::quotient<B>(Unit_1<S>(1), det_a);
    fx::detail::g_status = saved;
    return r;
  } else {
    return quotient<B>(Unit_1<S>(1), det_a);
  }
}

/// beta outside the neighbourhood: 1/det A, regularised to |beta| <= beta_max as
/// det A / (det A^2 + lambda^2), lambda = 1 / (2 beta_max), smooth through det A = 0.
template <class S>
constexpr Beta_inv_kgm3<S> vibration_suppression_beta(DetA_kgm3<S> det_a, Beta_inv_kgm3<S> beta_max) {
  using B = Beta_inv_kgm3<S>;
  if (!(B(0) < beta_max)) return det_a == DetA_kgm3<S>(0) ? B(0) : quotient<B>(Unit_1<S>(1), det_a);
  const DetA_kgm3<S> lam = quotient<DetA_kgm3<S>>(Unit_1<S>(1), B(B(2) * beta_max));
  return quotient<B>(det_a, BetaDen<S>(det_a * det_a + lam * lam));
}
/// The regularisation's lambda = 1 / (2 beta_max), for beta_max > 0.
template <class S> constexpr DetA_kgm3<S> regularisation_lambda(Beta_inv_kgm3<S> beta_max) {
  using B = Beta_inv_kgm3<S>;
  return quotient<DetA_kgm3<S>>(Unit_1<S>(1), B(B(2) * beta_max));
}
/// vibration_suppression_beta with lambda given (lam == regularisation_lambda(beta_max)):
/// the same value.
template <class S>
constexpr Beta_inv_kgm3<S> vibration_suppression_beta(DetA_kgm3<S> det_a, Beta_inv_kgm3<S> beta_max, DetA_kgm3<S> lam) {
  using B = Beta_inv_kgm3<S>;
  if (!(B(0) < beta_max)) return det_a == DetA_kgm3<S>(0) ? B(0) : quotient<B>(Unit_1<S>(1), det_a);
  return quotient<B>(det_a, BetaDen<S>(det_a * det_a + lam * lam));
}

/// The joint reference acceleration, affine in the base acceleration:
/// qdd_r = qdd0 + a_b * qdd1.
template <class S> struct AffineAccel {
  Vec3<JointAccel_rad_s2<S>> qdd0;
  Vec3<Pinv_1_m<S>> qdd1;  ///< rad/s^2 per m/s^2 of base acceleration
};

/// Eq. (13) with the null vector n = k (w_m^r - hdot_bm qdot - h_bm J_e^+ u).
template <class S>
AffineAccel<S> eq13_reference(const ModelTerms<S>& m, const Mat32<Pinv_1_m<S>>& je_pinv,
                              const Vec2<TipAccel_m_s2<S>>& vdot_e_ref, Beta_inv_kgm3<S> beta, Force_N<S> wm_ref_N) {
  using JA = JointAccel_rad_s2<S>;
  using F = Force_N<S>;
  const Vec2<TipAccel_m_s2<S>> u0 = (vdot_e_ref - m.je_dot_qd).template cast<TipAccel_m_s2<S>>();
  const Vec2<Unit_1<S>> ex(Unit_1<S>(1), Unit_1<S>(0));
  const Vec3<JA> p0 = (je_pinv * u0).template cast<JA>();
  const Vec3<Pinv_1_m<S>> p1 = (-(je_pinv * ex)).template cast<Pinv_1_m<S>>();
  AffineAccel<S> r{};
  const NullCoef<S> n0 = NullCoef<S>(beta * F(F(wm_ref_N - m.h_bm_dot_qd) - F(m.h_bm.dot(p0.transpose()))));
  r.qdd0 = (p0 + n0 * m.kernel).template cast<JA>();
  const NullCoefPerAccel<S> n1 = NullCoefPerAccel<S>(beta * Mass_kg<S>(m.h_bm.dot(p1.transpose())));
  r.qdd1 = (p1 - n1 * m.kernel).template cast<Pinv_1_m<S>>();
  return r;
}

/// Eq. (18): tip y and CoM x accelerations; independent of the base acceleration.
template <class S>
bool eq18_reference(const ModelTerms<S>& m, TipAccel_m_s2<S> vdot_ey_ref, TipAccel_m_s2<S> vdot_cx_ref,
                    Vec3<JointAccel_rad_s2<S>>& qdd) {
  using P = Position_m<S>;
  using TA = TipAccel_m_s2<S>;
  Mat23<P> j;
  j.row(0) = m.je.row(1);
  for (int i = 0; i < 3; ++i) j(1, i) = divide<P>(m.h_bm[i], m.inv_m_tot);
  Mat32<Pinv_1_m<S>> jp;
  if (!right_pinv<S>(j, jp)) return false;
  const Vec2<TA> rhs(TA(vdot_ey_ref - m.je_dot_qd.y()), TA(vdot_cx_ref - divide<TA>(m.h_bm_dot_qd, m.inv_m_tot)));
  qdd = (jp * rhs).template cast<JointAccel_rad_s2<S>>();
  return true;
}

/// gamma = (h_bm J_e^+)_x / m_tot: CoM x speed per tip x speed for motion without
/// self-motion (qdot = J_e^+ v_e). At the fold h_bm = a J_ex + b J_ey exactly, so there
/// gamma = a / m_tot is the only possible ratio (notes: tip speed ~ 8.7 x CoM speed).
template <class S> Ratio_1<S> com_tip_speed_ratio(const ModelTerms<S>& m, const Mat32<Pinv_1_m<S>>& je_pinv) {
  const Eigen::Matrix<Mass_kg<S>, 1, 2> ab = (m.h_bm * je_pinv).template cast<Mass_kg<S>>();
  return divide<Ratio_1<S>>(ab(0, 0), m.inv_m_tot);
}

/// v_cx_bar sized for passage: the CoM speed that carries the planned tip speed.
template <class S>
ComSpeed_m_s<S> passage_com_speed(const ModelTerms<S>& m, const Mat32<Pinv_1_m<S>>& je_pinv,
                                  TipVelocity_m_s<S> planned_tip_vx_m_s) {
  return ComSpeed_m_s<S>(com_tip_speed_ratio(m, je_pinv) * planned_tip_vx_m_s);
}

/// The law's fault, latched in st; out (as the law filled it so far) gets zero torque and
/// the fault's mode, fault and flags.
template <class S> void set_fault_output(ControllerState<S>& st, Fault f, ControlOutput<S>& out) {
  if (st.fault == Fault::kNone) st.fault = f;
  st.mode = Mode::kFault;
  out.tau_Nm.setZero();
  out.mode = Mode::kFault;
  out.fault = st.fault;
  out.flags = st.flags;
}

/// Every x finite (math::isfinite of each). double and float: x * 0 is +-0 for a finite x
/// and NaN for an infinite or NaN one, so the sum of the products is +-0 (== 0) exactly
/// when all are finite: one compare instead of one test per value (control_law_test
/// checks it against the tests one by one).
template <class S, class... X> bool all_finite(X... xs) {
  if constexpr (std::is_floating_point_v<S>) {
    return ((xs * S(0)) + ...) == S(0);
  } else {
    return (math::isfinite(xs) && ...);
  }
}

/// Tip feedback, eq. (14), one axis: a_d + K_d (v_d - v) + K_p (x_d - x).
template <class S>
TipAccel_m_s2<S> tip_feedback(TipAccel_m_s2<S> a_d, Gain_1_s<S> kd, TipVelocity_m_s<S> v_d, TipVelocity_m_s<S> v,
                              Gain_1_s2<S> kp, Position_m<S> x_d, Position_m<S> x) {
  using TA = TipAccel_m_s2<S>;
  return TA(TA(a_d + TA(kd * TipVelocity_m_s<S>(v_d - v))) + TA(kp * Position_m<S>(x_d - x)));
}

/// One control cycle at time t_s, with the model terms m = compute_model(arm,
/// meas.q_rad, meas.qd_rad_s) already evaluated by the caller (the firmware cycle needs
/// them for the base estimator too; evaluating them once per cycle is enough).
/// The output is written into out (the firmware cycle's report: no copy of it per cycle);
/// every member of out is assigned, whatever out held before.
template <class S>
FLEXARM_FLATTEN void control_step_into(const ArmParams<S>& arm, const ControlParams<S>& cp, ControllerState<S>& st,
                                       const Measurement<S>& meas, Time_s<S> t_s, const ModelTerms<S>& m,
                                       ControlOutput<S>& out) {
  using P = Position_m<S>;
  using V = TipVelocity_m_s<S>;
  using TA = TipAccel_m_s2<S>;
  using CS = ComSpeed_m_s<S>;
  using B = Beta_inv_kgm3<S>;
  using F = Force_N<S>;
  using T = Time_s<S>;
  // The output is made where the law has it (a fault before that gives a zero one): no
  // zero fill of the whole struct before its members are assigned.
  auto fault_output = [&](Fault f) {
    out = ControlOutput<S>{};
    set_fault_output(st, f, out);
  };
  if (st.mode == Mode::kFault) return fault_output(st.fault);
  if constexpr (kIsFixed<S>) {
    // The model terms were computed before this call: a saturation there is a fault too.
    if (fx::status().overflow) return fault_output(Fault::kArithmeticOverflow);
  }

  const bool finite =
      all_finite<S>(meas.base_deflection_m, meas.base_velocity_m_s, meas.base_accel_m_s2, t_s, meas.q_rad[0],
                    meas.qd_rad_s[0], meas.q_rad[1], meas.qd_rad_s[1], meas.q_rad[2], meas.qd_rad_s[2]);
  if (!finite) return fault_output(Fault::kNonFiniteInput);
  for (int i = 0; i < 3; ++i) {
    if (cp.joint_speed_limit_rad_s < math::abs(meas.qd_rad_s[i])) return fault_output(Fault::kJointSpeedLimit);
  }
  if (cp.base_deflection_limit_m < math::abs(meas.base_deflection_m)) return fault_output(Fault::kBaseDeflectionLimit);

  // J_e^+ = J_e^T (J_e J_e^T)^-1: the singularity test on J_e J_e^T every cycle, the
  // inverse only where the law uses it (outside the neighbourhood, at an entry; eq. (18)
  // inside has its own): the same values, computed once.
  Mat32<Pinv_1_m<S>> je_pinv_value;
  if constexpr (kIsFixed<S>) je_pinv_value.setZero();  // assigned before use; GCC cannot see it (flatten)
  bool have_je_pinv = false;
  Gram<S> je_gram;
  if constexpr (kIsFixed<S>) {
    je_gram = gram<S>(m.je);
    if (!je_gram.regular()) return fault_output(Fault::kKinematicSingularity);
  } else {
    // double and float: at once (right_pinv), as before (measured on the M4F: the lazy
    // form cost more than the inverse it saves inside the neighbourhood).
    if (!right_pinv<S>(m.je, je_pinv_value)) return fault_output(Fault::kKinematicSingularity);
  }
  auto je_pinv = [&]() -> const Mat32<Pinv_1_m<S>>& {
    if constexpr (kIsFixed<S>) {
      if (!have_je_pinv) {
        pinv_from_gram<S>(m.je, je_gram, je_pinv_value);
        have_je_pinv = true;
      }
    }
    return je_pinv_value;
  };

  const Deflection_m<S> xb = meas.base_deflection_m;
  const BaseVelocity_m_s<S> vb = meas.base_velocity_m_s;
  const Vec2<P> tip = (m.tip_m + Vec2<P>(P(xb), P(0))).template cast<P>();
  const Vec2<V> tip_v = (m.je * meas.qd_rad_s + Vec2<V>(V(vb), V(0))).template cast<V>();
  const CS vcx = divide<CS>(m.coupling_momentum_Ns, m.inv_m_tot);
  B beta_vs = B(0);
  if constexpr (kIsFixed<S>) {
    // Fixed point: lambda (a quotient, ~70 instructions on a Cortex-M3) once per beta_max,
    // not per cycle; double and float divide (one instruction on an FPU).
    if (B(0) < cp.beta_max_inv_kgm3 && !(st.lambda_beta_max == cp.beta_max_inv_kgm3)) {
      st.lambda = regularisation_lambda<S>(cp.beta_max_inv_kgm3);
      st.lambda_beta_max = cp.beta_max_inv_kgm3;
    }
    beta_vs = vibration_suppression_beta<S>(m.det_a, cp.beta_max_inv_kgm3, st.lambda);
  } else {
    beta_vs = vibration_suppression_beta<S>(m.det_a, cp.beta_max_inv_kgm3);
  }
  const InvDetA_inv_kgm3<S> inv_det = inverse_det_a<S>(m.det_a);
  if (B(0) < cp.beta_max_inv_kgm3 && cp.beta_max_inv_kgm3 < math::abs(inv_det)) st.flags |= flag::kBetaLimited;

  const Strategy strategy = st.scenario.strategy;

  // --- neighbourhood entry / exit (paper Sec. III, thresholds a_max, d_max) -----------
  const bool momentum = strategy == Strategy::kMomentumConservation;
  auto hold_speed = [&]() {
    if (cp.hold_speed == HoldSpeed::kSampled) return vcx;
    const TipTarget<S> planned = tip_target(st.path, evaluate(st.plan, t_s));
    return CS(cp.hold_speed_gain * passage_com_speed(m, je_pinv(), planned.v_m_s.x()));
  };
  const bool may_enter =
      st.mode == Mode::kVibrationSuppression && cp.entry_guard_s <= t_s && t_s < st.plan_end_s &&
      fold_entry_allowed<S>(st.scenario.fold_plan, st.entries, cp.max_entries, m.det_a, st.prev_det_a);
  if (may_enter) {
    const bool on_accel = cp.entry_base_accel_m_s2 <= math::abs(meas.base_accel_m_s2);
    const bool on_beta = B(0) < cp.entry_beta_inv_kgm3 && cp.entry_beta_inv_kgm3 <= math::abs(inv_det);
    if (on_accel || on_beta) {
      st.mode = Mode::kNeighbourhood;
      st.flags |= on_accel ? flag::kEnteredOnAccel : flag::kEnteredOnBeta;
      st.flags &= ~flag::kExitArmed;
      st.t_in_s = t_s;
      ++st.entries;
      if (momentum) {
        st.vcx_hold_m_s = hold_speed();
        st.com_ref = {t_s, cp.hold_ramp_s, vcx, st.vcx_hold_m_s};
      }
    }
  } else if (st.mode == Mode::kNeighbourhood) {
    const bool beyond = cp.exit_beta_inv_kgm3 < math::abs(inv_det);
    if (beyond) st.flags |= flag::kExitArmed;
    if ((st.flags & flag::kExitArmed) != 0U && !beyond) {
      st.mode = Mode::kVibrationSuppression;
      st.t_out_s = t_s;
      // Return the coupling momentum to zero smoothly (robust) or by the bleed alone.
      st.com_ref = {t_s, cp.release_ramp_s, T(0) < cp.release_ramp_s ? vcx : CS(0), CS(0)};
      st.fold_blend_pending = fold_plan_active(st.scenario.fold_plan);
      if (momentum) {
        // Re-plan from the nonzero state at t_out to the stationary end (Sec. IV.C).
        const PathPoint<S> now = project_onto_path(st.path, tip, tip_v, st.last_tip_accel_m_s2);
        T dur = T(st.plan_end_s - t_s);
        if (dur < cp.replan_min_s) dur = cp.replan_min_s;
        st.plan = quintic_to_rest<S>(t_s, dur, now.s, now.sd_1_s, now.sdd_1_s2, PathParam_1<S>(1));
        st.plan_end_s = T(t_s + dur);
        st.flags |= flag::kReplanned;
      }
    }
  }
  st.prev_det_a = m.det_a;
  if (T(st.plan.t0_s + st.plan.duration_s) <= t_s) st.flags |= flag::kMotionDone;

  // --- reference joint acceleration --------------------------------------------------
  const bool inside = st.mode == Mode::kNeighbourhood;
  AffineAccel<S> ref{};
  B beta = beta_vs;
  // Inside with momentum conservation, the reparameterisation s = s(x_ex): the tip's x
  // is free, y tracks the line; otherwise the plan.
  const bool reparameterised = inside && strategy == Strategy::kMomentumConservation;
  const PathPoint<S> pp =
      reparameterised ? project_onto_path(st.path, tip, tip_v, st.last_tip_accel_m_s2) : evaluate(st.plan, t_s);
  const TipTarget<S> des = tip_target(st.path, pp);
  if (reparameterised) {
    const TA vdot_ey =
        tip_feedback<S>(des.a_m_s2.y(), cp.kd_y_1_s, des.v_m_s.y(), tip_v.y(), cp.kp_y_1_s2, des.x_m.y(), tip.y());
    CS vref = CS(0);
    TA vff = TA(0);
    evaluate(st.com_ref, t_s, vref, vff);
    const TA vdot_cx = TA(vff + TA(cp.km_1_s * CS(vref - vcx)));
    if (!eq18_reference(m, vdot_ey, vdot_cx, ref.qdd0)) return fault_output(Fault::kKinematicSingularity);
    ref.qdd1.setZero();
    beta = B(0);
  } else {
    if (inside && strategy == Strategy::kVibrationSuppressionOff) beta = B(0);
    const Vec2<TA> vdot_e(
        tip_feedback<S>(des.a_m_s2.x(), cp.kd_x_1_s, des.v_m_s.x(), tip_v.x(), cp.kp_x_1_s2, des.x_m.x(), tip.x()),
        tip_feedback<S>(des.a_m_s2.y(), cp.kd_y_1_s, des.v_m_s.y(), tip_v.y(), cp.kp_y_1_s2, des.x_m.y(), tip.y()));
    CS vref = CS(0);
    TA vff = TA(0);
    // Anticipation before the first entry; after an exit only if asked (AfterExit),
    // otherwise the release ramp of release_ramp set at the exit. A fold plan (fold-planner)
    // sets the gain per fold and blends at each exit.
    const bool anticipate = cp.anticipation_after_exit == AfterExit::kAnticipate || st.entries == 0;
    if (momentum && !inside && fold_plan_active(st.scenario.fold_plan)) {
      const Ratio_1<S> gamma =
          Ratio_1<S>(fold_anticipation_gain<S>(st.scenario.fold_plan, st.entries, cp.com_anticipation_gain) *
                     com_tip_speed_ratio(m, je_pinv()));
      fold_speed_reference<S>(st.com_ref, st.fold_blend_pending, gamma, des.v_m_s.x(), des.a_m_s2.x(), vcx, t_s,
                              cp.release_ramp_s, vref, vff);
    } else if (momentum && Ratio_1<S>(0) < cp.com_anticipation_gain && !inside && anticipate) {
      const Ratio_1<S> gamma = Ratio_1<S>(cp.com_anticipation_gain * com_tip_speed_ratio(m, je_pinv()));
      vref = CS(gamma * des.v_m_s.x());
      vff = TA(gamma * des.a_m_s2.x());
    } else {
      evaluate(st.com_ref, t_s, vref, vff);
    }
    const F wm_ref = F(F(cp.gb_Ns_m * vb) + F(m.m_tot * TA(vff + TA(cp.momentum_bleed_1_s * CS(vref - vcx)))));
    ref = eq13_reference(m, je_pinv(), vdot_e, beta, wm_ref);
  }

  // --- base acceleration for eq. (12) -------------------------------------------------
  BaseAccel_m_s2<S> ab = meas.base_accel_m_s2;
  if (cp.base_accel_source == BaseAccelSource::kModel) {
    const Mass_kg<S> den = Mass_kg<S>(m.hb + Mass_kg<S>(m.h_bm.dot(ref.qdd1.transpose())));
    if (!(math::abs(den) > Mass_kg<S>(Mass_kg<S>(1e-6) * m.hb))) return fault_output(Fault::kAlgebraicLoopSingular);
    ab = quotient<BaseAccel_m_s2<S>>(
        -F(F(F(F(arm.base_stiffness_N_m * xb) + F(arm.base_damping_Ns_m * vb)) + F(m.h_bm.dot(ref.qdd0.transpose()))) +
           m.h_bm_dot_qd),
        den);
  }
  const Vec3<JointAccel_rad_s2<S>> qdd = (ref.qdd0 + ab * ref.qdd1).template cast<JointAccel_rad_s2<S>>();

  // --- eq. (12) ----------------------------------------------------------------------
  Vec3<Torque_Nm<S>> dq;
  for (int i = 0; i < 3; ++i) dq[i] = Torque_Nm<S>(arm.joint_damping_Nms_rad[i] * meas.qd_rad_s[i]);
  const Vec3<Torque_Nm<S>> tau =
      ((((m.hm * qdd).template cast<Torque_Nm<S>>() + (ab * m.h_bm.transpose()).template cast<Torque_Nm<S>>())
            .template cast<Torque_Nm<S>>() +
        dq) +
       m.cm)
          .template cast<Torque_Nm<S>>();

  st.last_tip_accel_m_s2 =
      ((((m.je * qdd).template cast<TA>() + m.je_dot_qd).template cast<TA>() + Vec2<TA>(TA(ab), TA(0))))
          .template cast<TA>();
  out.tau_Nm = tau;
  out.mode = st.mode;
  out.fault = Fault::kNone;
  out.flags = st.flags;
  out.det_a = m.det_a;
  out.beta = beta;
  out.com_speed_m_s = vcx;
  out.base_accel_used_m_s2 = ab;
  out.tip_m = tip;
  out.tip_v_m_s = tip_v;
  out.tip_desired_m = des.x_m;
  out.s = pp.s;
  out.qdd_ref_rad_s2 = qdd;
  if constexpr (kIsFixed<S>) {
    if (fx::status().overflow) return set_fault_output(st, Fault::kArithmeticOverflow, out);
  }
  for (int i = 0; i < 3; ++i) {
    if (!math::isfinite(out.tau_Nm[i])) return set_fault_output(st, Fault::kNonFiniteOutput, out);
    if (cp.torque_limit_Nm < math::abs(out.tau_Nm[i])) return set_fault_output(st, Fault::kTorqueLimit, out);
  }
}

/// control_step_into, the output returned.
template <class S>
ControlOutput<S> control_step(const ArmParams<S>& arm, const ControlParams<S>& cp, ControllerState<S>& st,
                              const Measurement<S>& meas, Time_s<S> t_s, const ModelTerms<S>& m) {
  ControlOutput<S> out;
  control_step_into(arm, cp, st, meas, t_s, m, out);
  return out;
}

/// One control cycle at time t_s (evaluates the model itself). Fixed point: clears the
/// sticky status first, so a saturation anywhere in this cycle is this cycle's fault.
template <class S>
ControlOutput<S> control_step(const ArmParams<S>& arm, const ControlParams<S>& cp, ControllerState<S>& st,
                              const Measurement<S>& meas, Time_s<S> t_s) {
  if constexpr (kIsFixed<S>) fx::clear_status();
  return control_step(arm, cp, st, meas, t_s, compute_model(arm, meas.q_rad, meas.qd_rad_s));
}

}  // namespace flexarm::fw
