// The cycle's two observers, one design (design_observer: a two-state steady-state
// Kalman filter on a known model, zero-order hold, designed in constexpr double).
//
// Base state from the strain gauge alone (BaseEstimator): deflection in; deflection,
// velocity and acceleration out, on the known base dynamics (paper eq. (4), base row)
//     H_b xdd + d_b xd + k_b x = -w_m,     w_m = h_bm qdd + hdot_bm qdot,
// where the imposed force w_m is known from the controller's own reference: the joint
// reference acceleration qdd_ref that the drives apply over the interval (one period of
// actuation latency, see cycle.hpp) and the estimated joint state.
//
//   state z = [x, v]^T,  z_k^- = Phi z_{k-1} + Gamma u_{k-1},   u = -w_m / H_b
//   z_k = z_k^- + L (y_k - x_k^-)                  (y: gauge deflection, 1 nm LSB)
//   a_k = (-k_b x_k - d_b v_k - w_m(t_k^+)) / H_b  (model acceleration at the sample)
// Noise model (docs/hil.md "Base-state estimator"):
//   measurement: the 1 nm quantisation, sigma_y = 1 nm / sqrt(12) = 2.9e-10 m;
//   process: an unmodelled base force of sigma_w per sample (default 1 mN: the reaction
//   force error from qdd != qdd_ref and the quantised joint feedback).
//
// Joint state from the encoder and the 0x2010 velocity (JointObserver): a double
// integrator per joint driven by the reference acceleration whose torque acted, both
// measurements with their quantisation as noise (docs/hil.md "Joint-state observer",
// the choice: docs/interpretation.md 5). The joint accelerations are the reference's
// (never a difference of quantised velocities).
// Heap-free, exception-free; fixed-size Eigen only.
#pragma once

#include "flexarm/fw/model.hpp"
#include "flexarm/fw/params.hpp"
#include "flexarm/fw/scalar.hpp"
#include "flexarm/fw/types.hpp"
#include "flexarm/hal/units.hpp"
#include "flexarm/hal/canopen.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace flexarm::fw {

/// Design-time parameters (the design runs in double): S for double and float, double
/// for the fixed-point family, whose formats would round sigma_y = 2.9e-10 m.
template <class S> using EstimatorReal = std::conditional_t<std::is_arithmetic_v<S>, S, double>;

/// Standard deviation of a uniform rounding error, per LSB: 1 / sqrt(12).
inline constexpr double kQuantisationSigmaPerLsb = 0.28867513459481287;

template <class S> struct EstimatorParams {
  using R = EstimatorReal<S>;
  R period_s =
      R(hal::canopen::
            kCyclePeriod_s);  ///< sample period (one control cycle; fw::Cycle sets it from CycleConfig::period_ns)
  // --- base (gauge) -------------------------------------------------------------------
  R force_noise_N = R(1e-3);                   ///< sigma_w: unmodelled base force per sample
  R meas_noise_m = R(2.8867513459481287e-10);  ///< sigma_y: 1 nm / sqrt(12)
  /// Explicit gains [l_x, l_v] (l_v in 1/s); used instead of the Kalman gain if l_x > 0.
  R gain_x = R(0);
  R gain_v_1_s = R(0);
  // --- joints (encoder and velocity, docs/hil.md "Joint-state observer") ---------------
  /// false: the law gets the drives' position and velocity as received (no observer).
  bool joint_observer = true;
  /// sigma_a: unmodelled joint acceleration per sample (qdd applied - qdd_ref of the
  /// cycle whose torque acted), rad/s^2. Chosen from measurements, docs/interpretation.md 5.
  R joint_accel_noise_rad_s2 = R(1e-2);
  /// sigma_q: the encoder's quantisation, 2 pi / 2^20 rad / sqrt(12).
  R joint_pos_noise_rad = R(hal::units::kRadPerCount * kQuantisationSigmaPerLsb);
  /// sigma_qd: the 0x2010 velocity quantisation, 16 counts/s / sqrt(12).
  R joint_vel_noise_rad_s = R(hal::units::kRadPerSecPerLsb * kQuantisationSigmaPerLsb);
};

template <class S> struct BaseEstimate {
  Deflection_m<S> deflection_m = Deflection_m<S>(0);
  BaseVelocity_m_s<S> velocity_m_s = BaseVelocity_m_s<S>(0);
  BaseAccel_m_s2<S> accel_m_s2 = BaseAccel_m_s2<S>(0);
};

/// The one observer design (both observers of the cycle): a two-state system
///   z = [x, v]^T,  zdot = [[0, 1], [a10, a11]] z + [0; 1] u,
/// zero-order hold over dt (Phi, Gamma, matrix exponential series), process noise
/// sigma_u on u per sample, measurement x (sigma_x) and, if sigma_v > 0, also v
/// (sigma_v); gain L (2 x 2, column 1 zero when v is not measured): the steady-state
/// Kalman gain of the discrete Riccati equation, iterated until a gain change below 1e-13
/// (a resolution float and the fixed-point formats do not have, so the design runs in
/// double for every scalar and the results are converted).
/// Plain double arithmetic, constexpr (no Eigen, no library call; 2x2 products as
/// a(i,0)*b(0,j) + a(i,1)*b(1,j), -ffp-contract=off): evaluated at compile time it leaves
/// no floating-point code in an image (the fixed-point firmware on a core without FPU,
/// mps2-an385; docs/target-notes.md); evaluated at run time (Cycle's first constructor) it
/// gives the same bits.
struct ObserverDesign {
  double phi[2][2] = {{1.0, 0.0}, {0.0, 1.0}};
  double gamma[2] = {0.0, 0.0};
  double gain[2][2] = {{0.0, 0.0}, {0.0, 0.0}};  ///< [state][measurement]: x, v
  /// false: the parameters are not usable (non-positive period, non-positive noise) or
  /// the Riccati iteration did not converge to a finite gain.
  bool ok = false;
};

namespace detail {
struct M2 {
  double m[2][2] = {{0.0, 0.0}, {0.0, 0.0}};
};
constexpr M2 mul(const M2& a, const M2& b) {
  M2 r{};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) r.m[i][j] = a.m[i][0] * b.m[0][j] + a.m[i][1] * b.m[1][j];
  return r;
}
constexpr M2 mul_bt(const M2& a, const M2& b) {  // a * b^T
  M2 r{};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) r.m[i][j] = a.m[i][0] * b.m[j][0] + a.m[i][1] * b.m[j][1];
  return r;
}
constexpr M2 eye(double d) {
  M2 r{};
  r.m[0][0] = d;
  r.m[1][1] = d;
  return r;
}
constexpr double cabs(double x) { return x < 0.0 ? -x : x; }
constexpr bool finite(double x) { return x == x && cabs(x) < 1e300; }
/// x * 2^e, exact for normal results.
constexpr double ldexp_exact(double x, int e) {
  for (; e > 0; --e) x *= 2.0;
  for (; e < 0; ++e) x *= 0.5;
  return x;
}
}  // namespace detail

constexpr ObserverDesign design_observer(double a10, double a11, double dt, double sigma_u, double sigma_x,
                                         double sigma_v) {
  using detail::M2;
  ObserverDesign d{};
  if (!(0.0 < dt) || !(0.0 < sigma_x) || !(0.0 <= sigma_v) || !(0.0 <= sigma_u)) return d;
  M2 a{};
  a.m[0][0] = 0.0;
  a.m[0][1] = 1.0;
  a.m[1][0] = a10;
  a.m[1][1] = a11;
  // Phi = sum (A dt)^n / n!, Gamma = sum A^n dt^(n+1) / (n+1)! [0; 1]; |A dt| ~ 0.013.
  M2 term = detail::eye(1.0);
  M2 phi = detail::eye(1.0);
  M2 gam = detail::eye(1.0);
  for (auto& row : gam.m)
    for (double& v : row) v = v * dt;
  for (int n = 1; n < 12; ++n) {
    M2 t = detail::mul(term, a);
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) {
        term.m[i][j] = t.m[i][j] * dt / static_cast<double>(n);
        phi.m[i][j] += term.m[i][j];
        gam.m[i][j] += term.m[i][j] * dt / static_cast<double>(n + 1);
      }
  }
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) d.phi[i][j] = phi.m[i][j];
  for (int i = 0; i < 2; ++i) d.gamma[i] = gam.m[i][0] * 0.0 + gam.m[i][1] * 1.0;
  M2 q{};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) q.m[i][j] = (d.gamma[i] * d.gamma[j]) * (sigma_u * sigma_u);
  const double rx = sigma_x * sigma_x;
  const double rv = sigma_v * sigma_v;
  const bool measure_v = 0.0 < sigma_v;
  M2 pm = detail::eye(1e-6);
  M2 k{};
  for (int it = 0; it < 200000; ++it) {
    const M2 pp0 = detail::mul_bt(detail::mul(phi, pm), phi);
    M2 pp{};
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) pp.m[i][j] = pp0.m[i][j] + q.m[i][j];
    M2 kn{};
    M2 ikc = detail::eye(1.0);
    if (measure_v) {
      // K = P (P + R)^-1, R = diag(rx, rv)
      const double s00 = pp.m[0][0] + rx;
      const double s11 = pp.m[1][1] + rv;
      const double det = s00 * s11 - pp.m[0][1] * pp.m[1][0];
      M2 sinv{};
      sinv.m[0][0] = s11 / det;
      sinv.m[0][1] = -pp.m[0][1] / det;
      sinv.m[1][0] = -pp.m[1][0] / det;
      sinv.m[1][1] = s00 / det;
      kn = detail::mul(pp, sinv);
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) ikc.m[i][j] -= kn.m[i][j];
    } else {
      const double den = pp.m[0][0] + rx;
      kn.m[0][0] = pp.m[0][0] / den;
      kn.m[1][0] = pp.m[1][0] / den;
      ikc.m[0][0] -= kn.m[0][0];
      ikc.m[1][0] -= kn.m[1][0];
    }
    pm = detail::mul(ikc, pp);
    // pm = 0.5 * (pm + pm^T), column by column in place (as Eigen evaluated it)
    pm.m[0][0] = 0.5 * (pm.m[0][0] + pm.m[0][0]);
    pm.m[1][0] = 0.5 * (pm.m[1][0] + pm.m[0][1]);
    pm.m[0][1] = 0.5 * (pm.m[0][1] + pm.m[1][0]);
    pm.m[1][1] = 0.5 * (pm.m[1][1] + pm.m[1][1]);
    // change of the gain, each entry scaled to "per sample" (x: 1, v: 1/dt)
    const double dk = detail::cabs(kn.m[0][0] - k.m[0][0]) + detail::cabs(kn.m[1][0] - k.m[1][0]) * dt +
                      detail::cabs(kn.m[0][1] - k.m[0][1]) / dt + detail::cabs(kn.m[1][1] - k.m[1][1]);
    k = kn;
    if (it > 10 && dk < 1e-13) {
      bool fin = true;
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
          d.gain[i][j] = k.m[i][j];
          fin = fin && detail::finite(k.m[i][j]);
        }
      d.ok = fin;
      return d;
    }
  }
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) d.gain[i][j] = k.m[i][j];
  return d;
}

/// The base estimator's constants: design_observer on the base row of eq. (4)
/// (a10 = -k_b / H_b, a11 = -d_b / H_b, u = -w_m / H_b, gauge only) and the base
/// parameters; or the explicit gains of EstimatorParams.
struct ScalarEstimatorDesign {
  double phi[2][2] = {{1.0, 0.0}, {0.0, 1.0}};
  double gamma[2] = {0.0, 0.0};
  double gain[2] = {0.0, 0.0};
  double base_inertia_kg = 1.0;
  double base_stiffness_N_m = 0.0;
  double base_damping_Ns_m = 0.0;
  bool ok = false;
};

constexpr ScalarEstimatorDesign design_estimator_scalar(double hb, double kb, double db,
                                                        const EstimatorParams<double>& p) {
  ScalarEstimatorDesign d{};
  d.base_inertia_kg = hb;
  d.base_stiffness_N_m = kb;
  d.base_damping_Ns_m = db;
  if (!(0.0 < p.period_s) || !(0.0 < hb)) return d;
  const ObserverDesign o = design_observer(-kb / hb, -db / hb, p.period_s, p.force_noise_N / hb, p.meas_noise_m, 0.0);
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) d.phi[i][j] = o.phi[i][j];
    d.gamma[i] = o.gamma[i];
    d.gain[i] = o.gain[i][0];
  }
  d.ok = o.ok;
  if (0.0 < p.gain_x) {
    d.gain[0] = p.gain_x;
    d.gain[1] = p.gain_v_1_s;
    d.ok = true;
  }
  return d;
}

namespace detail {
/// A parameter of any scalar family as double, constexpr.
template <class T> constexpr double param_double(T v) {
  if constexpr (fx::is_fixed_v<T>) {
    return ldexp_exact(static_cast<double>(v.raw()), T::kExponent);
  } else {
    return static_cast<double>(v);
  }
}
/// EstimatorParams<S> as EstimatorParams<double>.
template <class S> constexpr EstimatorParams<double> params_double(const EstimatorParams<S>& p) {
  EstimatorParams<double> pd{};
  pd.period_s = param_double(p.period_s);
  pd.force_noise_N = param_double(p.force_noise_N);
  pd.meas_noise_m = param_double(p.meas_noise_m);
  pd.gain_x = param_double(p.gain_x);
  pd.gain_v_1_s = param_double(p.gain_v_1_s);
  pd.joint_observer = p.joint_observer;
  pd.joint_accel_noise_rad_s2 = param_double(p.joint_accel_noise_rad_s2);
  pd.joint_pos_noise_rad = param_double(p.joint_pos_noise_rad);
  pd.joint_vel_noise_rad_s = param_double(p.joint_vel_noise_rad_s);
  return pd;
}
}  // namespace detail

/// design_estimator_scalar from the controller's parameters (constexpr for every family).
template <class S>
constexpr ScalarEstimatorDesign design_estimator_scalar(const ArmParams<S>& arm, const EstimatorParams<S>& p) {
  using detail::param_double;
  return design_estimator_scalar(param_double(base_inertia_kg(arm)), param_double(arm.base_stiffness_N_m),
                                 param_double(arm.base_damping_Ns_m), detail::params_double(p));
}

/// The joint observer's design: design_observer for a double integrator per joint
/// (a10 = a11 = 0: eq. (12) cancels D_m qdot and c_m, so the drives realise the reference
/// acceleration), input the reference acceleration whose torque acted, measurements the
/// encoder position and the 0x2010 velocity.
template <class S> constexpr ObserverDesign design_joint_observer(const EstimatorParams<S>& p) {
  const EstimatorParams<double> pd = detail::params_double(p);
  return design_observer(0.0, 0.0, pd.period_s, pd.joint_accel_noise_rad_s2, pd.joint_pos_noise_rad,
                         pd.joint_vel_noise_rad_s);
}

/// v converted to quantity Q: from_double's rounding (nearest, ties away from zero),
/// constexpr, for values inside Q's range.
template <class Q> constexpr Q constexpr_from_double(double v) {
  if constexpr (fx::is_fixed_v<Q>) {
    const double s = detail::ldexp_exact(v, -Q::kExponent);
    auto t = static_cast<std::int64_t>(s);
    const double f = s - static_cast<double>(t);
    if (f >= 0.5) ++t;
    if (f <= -0.5) --t;
    return Q::from_raw(t);
  } else {
    return static_cast<Q>(v);
  }
}

template <class S> class BaseEstimator {
 public:
  /// Designs (design_estimator_scalar) and takes the constants. Returns false if the
  /// Riccati iteration did not converge or the parameters are not usable (non-positive
  /// period / mass).
  constexpr bool init(const ArmParams<S>& arm, const EstimatorParams<S>& p) {
    return init(design_estimator_scalar(arm, p));
  }
  /// Takes a design's constants, each converted to its quantity. Returns d.ok.
  constexpr bool init(const ScalarEstimatorDesign& d) {
    phi00_ = constexpr_from_double<Unit_1<S>>(d.phi[0][0]);
    phi01_ = constexpr_from_double<EstPhi01_s<S>>(d.phi[0][1]);
    phi10_ = constexpr_from_double<EstPhi10_1_s<S>>(d.phi[1][0]);
    phi11_ = constexpr_from_double<Unit_1<S>>(d.phi[1][1]);
    gamma0_ = constexpr_from_double<EstGamma0_s2<S>>(d.gamma[0]);
    gamma1_ = constexpr_from_double<EstGamma1_s<S>>(d.gamma[1]);
    gain_x_ = constexpr_from_double<Unit_1<S>>(d.gain[0]);
    gain_v_ = constexpr_from_double<EstGainV_1_s<S>>(d.gain[1]);
    hb_ = constexpr_from_double<Mass_kg<S>>(d.base_inertia_kg);
    inv_hb_ = make_reciprocal(hb_);
    kb_ = constexpr_from_double<Stiffness_N_m<S>>(d.base_stiffness_N_m);
    db_ = constexpr_from_double<Damping_Ns_m<S>>(d.base_damping_Ns_m);
    return d.ok;
  }
  /// Bitwise equality of the constants (a design computed two ways).
  [[nodiscard]] constexpr bool same_constants(const BaseEstimator& o) const {
    return phi00_ == o.phi00_ && phi01_ == o.phi01_ && phi10_ == o.phi10_ && phi11_ == o.phi11_ &&
           gamma0_ == o.gamma0_ && gamma1_ == o.gamma1_ && gain_x_ == o.gain_x_ && gain_v_ == o.gain_v_ &&
           hb_ == o.hb_ && kb_ == o.kb_ && db_ == o.db_;
  }

  /// Starts at a measured deflection, at rest.
  void reset(Deflection_m<S> deflection_m) {
    x_ = deflection_m;
    v_ = BaseVelocity_m_s<S>(0);
    started_ = true;
  }
  [[nodiscard]] bool started() const { return started_; }

  /// One sample. force_last_N: mean imposed force w_m over the interval that just ended;
  /// force_now_N: w_m acting from this sample on. have_meas false (gauge frame missing):
  /// prediction only.
  BaseEstimate<S> update(bool have_meas, Deflection_m<S> deflection_m, Force_N<S> force_last_N,
                         Force_N<S> force_now_N) {
    using D = Deflection_m<S>;
    using V = BaseVelocity_m_s<S>;
    using F = Force_N<S>;
    if (!started_) {
      reset(have_meas ? deflection_m : D(0));
    } else if constexpr (kFixedFormulas<S>) {
      // Element by element, each product rounded to the state's format (the rows of Phi
      // and Gamma have different units, so no single matrix format holds them).
      const BaseAccel_m_s2<S> u = divide<BaseAccel_m_s2<S>>(-force_last_N, inv_hb_);
      const D x = D(D(D(x_ * phi00_) + D(v_ * phi01_)) + D(gamma0_ * u));
      const V v = V(V(V(x_ * phi10_) + V(v_ * phi11_)) + V(gamma1_ * u));
      x_ = x;
      v_ = v;
      if (have_meas) {
        const D innovation = D(deflection_m - x_);
        x_ = D(x_ + D(gain_x_ * innovation));
        v_ = V(v_ + V(gain_v_ * innovation));
      }
    } else {
      Vec2<S> z(x_, v_);
      z = phi() * z + gamma() * (-force_last_N / hb_);
      if (have_meas) z += gain() * (deflection_m - z(0));
      x_ = z(0);
      v_ = z(1);
    }
    BaseEstimate<S> e{};
    e.deflection_m = x_;
    e.velocity_m_s = v_;
    e.accel_m_s2 = divide<BaseAccel_m_s2<S>>(F(F(F(-F(kb_ * x_)) - F(db_ * v_)) - force_now_N), inv_hb_);
    return e;
  }

  // The design's constants (double and float: the matrices the update multiplies).
  // (Member templates, so that an explicit instantiation for a fixed-point family does not
  // instantiate them.)
  template <class T = S>
  requires std::is_arithmetic_v<T>
  [[nodiscard]] Vec2<T> gain() const { return Vec2<T>(gain_x_, gain_v_); }
  template <class T = S>
  requires std::is_arithmetic_v<T>
  [[nodiscard]] Mat2<T> phi() const {
    Mat2<T> m;
    m << phi00_, phi01_, phi10_, phi11_;
    return m;
  }
  template <class T = S>
  requires std::is_arithmetic_v<T>
  [[nodiscard]] Vec2<T> gamma() const { return Vec2<T>(gamma0_, gamma1_); }

 private:
  Unit_1<S> phi00_ = Unit_1<S>(1);
  EstPhi01_s<S> phi01_ = EstPhi01_s<S>(0);
  EstPhi10_1_s<S> phi10_ = EstPhi10_1_s<S>(0);
  Unit_1<S> phi11_ = Unit_1<S>(1);
  EstGamma0_s2<S> gamma0_ = EstGamma0_s2<S>(0);
  EstGamma1_s<S> gamma1_ = EstGamma1_s<S>(0);
  Unit_1<S> gain_x_ = Unit_1<S>(0);
  EstGainV_1_s<S> gain_v_ = EstGainV_1_s<S>(0);
  Deflection_m<S> x_ = Deflection_m<S>(0);
  BaseVelocity_m_s<S> v_ = BaseVelocity_m_s<S>(0);
  Mass_kg<S> hb_ = Mass_kg<S>(1);
  Reciprocal<Mass_kg<S>> inv_hb_ = make_reciprocal(Mass_kg<S>(1));  ///< divisions by hb_
  Stiffness_N_m<S> kb_ = Stiffness_N_m<S>(0);
  Damping_Ns_m<S> db_ = Damping_Ns_m<S>(0);
  bool started_ = false;
};

template <class S> struct JointEstimate {
  Vec3<Angle_rad<S>> q_rad = Vec3<Angle_rad<S>>::Zero();
  Vec3<Rate_rad_s<S>> qd_rad_s = Vec3<Rate_rad_s<S>>::Zero();
};

/// Joint-state observer, one per joint with shared constants (design_joint_observer):
///   predict  q = q + dt qd + dt^2/2 u,  qd = qd + dt u   (u: the reference acceleration
///            whose torque the drives applied over the interval that just ended)
///   correct  [q; qd] += L [q_meas - q; qd_meas - qd]      (encoder, 0x2010 velocity)
/// Element by element in every scalar, each product rounded to the state's format.
/// Disabled (EstimatorParams::joint_observer false): the measurements pass through.
template <class S> class JointObserver {
 public:
  constexpr bool init(const ObserverDesign& d, bool enabled) {
    enabled_ = enabled;
    phi01_ = constexpr_from_double<EstPhi01_s<S>>(d.phi[0][1]);
    gamma0_ = constexpr_from_double<EstGamma0_s2<S>>(d.gamma[0]);
    gamma1_ = constexpr_from_double<EstGamma1_s<S>>(d.gamma[1]);
    l_qq_ = constexpr_from_double<Unit_1<S>>(d.gain[0][0]);
    l_qv_ = constexpr_from_double<EstPhi01_s<S>>(d.gain[0][1]);
    l_vq_ = constexpr_from_double<EstGainV_1_s<S>>(d.gain[1][0]);
    l_vv_ = constexpr_from_double<Unit_1<S>>(d.gain[1][1]);
    // The double integrator's Phi is [[1, dt], [0, 1]]; anything else is not this model.
    return !enabled || (d.ok && d.phi[0][0] == 1.0 && d.phi[1][0] == 0.0 && d.phi[1][1] == 1.0);
  }
  [[nodiscard]] constexpr bool same_constants(const JointObserver& o) const {
    return enabled_ == o.enabled_ && phi01_ == o.phi01_ && gamma0_ == o.gamma0_ && gamma1_ == o.gamma1_ &&
           l_qq_ == o.l_qq_ && l_qv_ == o.l_qv_ && l_vq_ == o.l_vq_ && l_vv_ == o.l_vv_;
  }
  [[nodiscard]] bool enabled() const { return enabled_; }

  /// One sample. have_meas bit i: joint i's feedback of this SYNC arrived (else
  /// prediction only); qdd_applied: see above.
  JointEstimate<S> update(std::uint8_t have_meas, const Vec3<Angle_rad<S>>& q_meas, const Vec3<Rate_rad_s<S>>& qd_meas,
                          const Vec3<JointAccel_rad_s2<S>>& qdd_applied) {
    using A = Angle_rad<S>;
    using R = Rate_rad_s<S>;
    JointEstimate<S> e{};
    if (!enabled_ || !started_) {
      for (int i = 0; i < 3; ++i) {
        q_[static_cast<std::size_t>(i)] = q_meas[i];
        v_[static_cast<std::size_t>(i)] = qd_meas[i];
      }
      started_ = enabled_;
      e.q_rad = q_meas;
      e.qd_rad_s = qd_meas;
      return e;
    }
    // The gains in locals, loaded once for the three joints (GCC reloaded them per joint).
    const Unit_1<S> l_qq = l_qq_;
    const EstPhi01_s<S> l_qv = l_qv_;
    const EstGainV_1_s<S> l_vq = l_vq_;
    const Unit_1<S> l_vv = l_vv_;
    for (int i = 0; i < 3; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const JointAccel_rad_s2<S> u = qdd_applied[i];
      A q = A(A(q_[k] + A(phi01_ * v_[k])) + A(gamma0_ * u));
      R v = R(v_[k] + R(gamma1_ * u));
      if ((have_meas & (1U << static_cast<unsigned>(i))) != 0U) {
        const A eq = A(q_meas[i] - q);
        const R ev = R(qd_meas[i] - v);
        q = A(q + A(A(l_qq * eq) + A(l_qv * ev)));
        v = R(v + R(R(l_vq * eq) + R(l_vv * ev)));
      }
      q_[k] = q;
      v_[k] = v;
      e.q_rad[i] = q;
      e.qd_rad_s[i] = v;
    }
    return e;
  }

 private:
  EstPhi01_s<S> phi01_ = EstPhi01_s<S>(0);
  EstGamma0_s2<S> gamma0_ = EstGamma0_s2<S>(0);
  EstGamma1_s<S> gamma1_ = EstGamma1_s<S>(0);
  Unit_1<S> l_qq_ = Unit_1<S>(0);
  EstPhi01_s<S> l_qv_ = EstPhi01_s<S>(0);
  EstGainV_1_s<S> l_vq_ = EstGainV_1_s<S>(0);
  Unit_1<S> l_vv_ = Unit_1<S>(0);
  std::array<Angle_rad<S>, 3> q_{Angle_rad<S>(0), Angle_rad<S>(0), Angle_rad<S>(0)};
  std::array<Rate_rad_s<S>, 3> v_{Rate_rad_s<S>(0), Rate_rad_s<S>(0), Rate_rad_s<S>(0)};
  bool enabled_ = false;
  bool started_ = false;
};

/// Both observers of the cycle, from one design function (design_observer).
template <class S> struct Estimators {
  BaseEstimator<S> base{};
  JointObserver<S> joints{};
  bool ok = false;  ///< both designs usable
  [[nodiscard]] constexpr bool same_constants(const Estimators& o) const {
    return ok == o.ok && base.same_constants(o.base) && joints.same_constants(o.joints);
  }
};

/// The cycle's observers for these parameters: constexpr for every family (the M3 image
/// evaluates it at compile time), the same bits at run time.
template <class S> constexpr Estimators<S> make_estimators(const ArmParams<S>& arm, const EstimatorParams<S>& p) {
  Estimators<S> e{};
  const bool base_ok = e.base.init(design_estimator_scalar(arm, p));
  const bool joints_ok = e.joints.init(design_joint_observer(p), p.joint_observer);
  e.ok = base_ok && joints_ok;
  return e;
}

/// Imposed force w_m = h_bm qdd + hdot_bm qdot at a model state.
template <class S> Force_N<S> imposed_force_N(const ModelTerms<S>& m, const Vec3<JointAccel_rad_s2<S>>& qdd) {
  return Force_N<S>(Force_N<S>(m.h_bm.dot(qdd.transpose())) + m.h_bm_dot_qd);
}

}  // namespace flexarm::fw
