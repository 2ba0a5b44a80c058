// Base-state estimator from the strain gauge alone: deflection in; deflection, velocity
// and acceleration out. A discrete steady-state Kalman (Luenberger) observer on the known
// base dynamics (paper eq. (4), base row)
//     H_b xdd + d_b xd + k_b x = -w_m,     w_m = h_bm qdd + hdot_bm qdot,
// where the imposed force w_m is known from the controller's own reference: the joint
// reference acceleration qdd_ref that the drives apply over the interval (one period of
// actuation latency, see cycle.hpp) and the measured joint state.
//
//   state z = [x, v]^T,  z_k^- = Phi z_{k-1} + Gamma u_{k-1},   u = -w_m / H_b
//   z_k = z_k^- + L (y_k - x_k^-)                  (y: gauge deflection, 1 nm LSB)
//   a_k = (-k_b x_k - d_b v_k - w_m(t_k^+)) / H_b  (model acceleration at the sample)
// Phi, Gamma: exact zero-order hold of the base dynamics (matrix exponential series);
// L: steady-state Kalman gain, iterated from the discrete Riccati equation at init(), in
// double for every scalar (design_estimator), the results converted to S.
// Noise model (the documented gain choice, docs/hil.md "Estimator"):
//   measurement: the 1 nm quantisation, sigma_y = 1 nm / sqrt(12) = 2.9e-10 m;
//   process: an unmodelled base force of sigma_w per sample (default 1 mN: the reaction
//   force error from qdd != qdd_ref and the quantised joint feedback).
// Heap-free, exception-free; fixed-size Eigen only.
#pragma once

#include "flexarm/fw/model.hpp"
#include "flexarm/fw/params.hpp"
#include "flexarm/fw/scalar.hpp"
#include "flexarm/fw/types.hpp"
#include "flexarm/hal/canopen.hpp"

#include <type_traits>

namespace flexarm::fw {

/// Design-time parameters (design_estimator runs in double): S for double and float,
/// double for the fixed-point family, whose formats would round sigma_y = 2.9e-10 m.
template <class S>
using EstimatorReal = std::conditional_t<std::is_arithmetic_v<S>, S, double>;

template <class S>
struct EstimatorParams {
  using R = EstimatorReal<S>;
  R period_s = R(hal::canopen::kCyclePeriod_s);  ///< sample period (one control cycle; fw::Cycle sets it from CycleConfig::period_ns)
  R force_noise_N = R(1e-3);      ///< sigma_w: unmodelled base force per sample
  R meas_noise_m = R(2.8867513459481287e-10);  ///< sigma_y: 1 nm / sqrt(12)
  /// Explicit gains [l_x, l_v] (l_v in 1/s); used instead of the Kalman gain if l_x > 0.
  R gain_x = R(0);
  R gain_v_1_s = R(0);
};

template <class S>
struct BaseEstimate {
  Deflection_m<S> deflection_m = Deflection_m<S>(0);
  BaseVelocity_m_s<S> velocity_m_s = BaseVelocity_m_s<S>(0);
  BaseAccel_m_s2<S> accel_m_s2 = BaseAccel_m_s2<S>(0);
};

/// The estimator's constants: discrete model (Phi, Gamma), gain L and the base
/// parameters, computed in double once (design_estimator) and converted to the
/// controller scalar by BaseEstimator<S>::init. The Riccati iteration's convergence test
/// (|dL| < 1e-13) lies below the resolution of float and of a fixed-point type.
struct EstimatorDesign {
  Mat2<double> phi = Mat2<double>::Identity();
  Vec2<double> gamma = Vec2<double>::Zero();
  Vec2<double> gain = Vec2<double>::Zero();
  double base_inertia_kg = 1.0;     ///< H_b
  double base_stiffness_N_m = 0.0;  ///< k_b
  double base_damping_Ns_m = 0.0;   ///< d_b
  /// false: the parameters are not usable (non-positive period / mass) or the Riccati
  /// iteration did not converge to a finite gain.
  bool ok = false;
};

/// Computes the discrete model and the gain in double (see EstimatorDesign).
inline EstimatorDesign design_estimator(double hb, double kb, double db, const EstimatorParams<double>& p) {
  EstimatorDesign d{};
  d.base_inertia_kg = hb;
  d.base_stiffness_N_m = kb;
  d.base_damping_Ns_m = db;
  if (!(0.0 < p.period_s) || !(0.0 < hb)) return d;
  Mat2<double> a;
  a << 0.0, 1.0, -kb / hb, -db / hb;
  // Phi = sum (A dt)^n / n!, Gamma = sum A^n dt^(n+1) / (n+1)! [0; 1]; |A dt| ~ 0.013.
  Mat2<double> term = Mat2<double>::Identity();
  Mat2<double> phi = Mat2<double>::Identity();
  Mat2<double> gam = Mat2<double>::Identity() * p.period_s;
  for (int n = 1; n < 12; ++n) {
    term = term * a * p.period_s / static_cast<double>(n);
    phi += term;
    gam += term * p.period_s / static_cast<double>(n + 1);
  }
  d.phi = phi;
  d.gamma = gam * Vec2<double>(0.0, 1.0);
  if (0.0 < p.gain_x) {
    d.gain = Vec2<double>(p.gain_x, p.gain_v_1_s);
    d.ok = true;
    return d;
  }
  // Steady-state Kalman gain: process noise enters as an acceleration u = w / H_b.
  const double su = p.force_noise_N / hb;
  const Mat2<double> q = (d.gamma * d.gamma.transpose()) * (su * su);
  const double r = p.meas_noise_m * p.meas_noise_m;
  Mat2<double> pm = Mat2<double>::Identity() * 1e-6;
  Vec2<double> k = Vec2<double>::Zero();
  for (int it = 0; it < 200000; ++it) {
    const Mat2<double> pp = d.phi * pm * d.phi.transpose() + q;
    const Vec2<double> kn = pp.col(0) / (pp(0, 0) + r);
    Mat2<double> ikc = Mat2<double>::Identity();
    ikc(0, 0) -= kn(0);
    ikc(1, 0) -= kn(1);
    pm = ikc * pp;
    pm = 0.5 * (pm + pm.transpose());
    const double dk = math::abs(kn(0) - k(0)) + math::abs(kn(1) - k(1)) * p.period_s;
    k = kn;
    if (it > 10 && dk < 1e-13) {
      d.gain = k;
      d.ok = math::isfinite(k(0)) && math::isfinite(k(1));
      return d;
    }
  }
  d.gain = k;
  return d;
}

/// The same from the controller's parameters in any scalar (converted with to_double).
template <class S>
EstimatorDesign design_estimator(const ArmParams<S>& arm, const EstimatorParams<S>& p) {
  EstimatorParams<double> pd{};
  pd.period_s = to_double(p.period_s);
  pd.force_noise_N = to_double(p.force_noise_N);
  pd.meas_noise_m = to_double(p.meas_noise_m);
  pd.gain_x = to_double(p.gain_x);
  pd.gain_v_1_s = to_double(p.gain_v_1_s);
  return design_estimator(to_double(base_inertia_kg(arm)), to_double(arm.base_stiffness_N_m),
                          to_double(arm.base_damping_Ns_m), pd);
}

/// The design of design_estimator in plain double arithmetic, constexpr (no Eigen, no
/// library call), with the same operations in the same order as the Eigen version
/// (2x2 products as a(i,0)*b(0,j) + a(i,1)*b(1,j), -ffp-contract=off). Evaluated at compile
/// time it leaves no floating-point code in an image: the fixed-point firmware on a core
/// without FPU (mps2-an385) gets its estimator constants this way (Cycle's constructor
/// with a BaseEstimator). docs/target-notes.md.
struct ScalarEstimatorDesign {
  double phi[2][2] = {{1.0, 0.0}, {0.0, 1.0}};
  double gamma[2] = {0.0, 0.0};
  double gain[2] = {0.0, 0.0};
  double base_inertia_kg = 1.0;
  double base_stiffness_N_m = 0.0;
  double base_damping_Ns_m = 0.0;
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
/// x * 2^e, exact for normal results.
constexpr double ldexp_exact(double x, int e) {
  for (; e > 0; --e) x *= 2.0;
  for (; e < 0; ++e) x *= 0.5;
  return x;
}
}  // namespace detail

constexpr ScalarEstimatorDesign design_estimator_scalar(double hb, double kb, double db,
                                                        const EstimatorParams<double>& p) {
  using detail::M2;
  ScalarEstimatorDesign d{};
  d.base_inertia_kg = hb;
  d.base_stiffness_N_m = kb;
  d.base_damping_Ns_m = db;
  if (!(0.0 < p.period_s) || !(0.0 < hb)) return d;
  M2 a{};
  a.m[0][0] = 0.0;
  a.m[0][1] = 1.0;
  a.m[1][0] = -kb / hb;
  a.m[1][1] = -db / hb;
  M2 term = detail::eye(1.0);
  M2 phi = detail::eye(1.0);
  M2 gam = detail::eye(1.0);
  for (auto& row : gam.m)
    for (double& v : row) v = v * p.period_s;
  for (int n = 1; n < 12; ++n) {
    M2 t = detail::mul(term, a);
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) {
        term.m[i][j] = t.m[i][j] * p.period_s / static_cast<double>(n);
        phi.m[i][j] += term.m[i][j];
        gam.m[i][j] += term.m[i][j] * p.period_s / static_cast<double>(n + 1);
      }
  }
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) d.phi[i][j] = phi.m[i][j];
  for (int i = 0; i < 2; ++i) d.gamma[i] = gam.m[i][0] * 0.0 + gam.m[i][1] * 1.0;
  if (0.0 < p.gain_x) {
    d.gain[0] = p.gain_x;
    d.gain[1] = p.gain_v_1_s;
    d.ok = true;
    return d;
  }
  const double su = p.force_noise_N / hb;
  M2 q{};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) q.m[i][j] = (d.gamma[i] * d.gamma[j]) * (su * su);
  const double r = p.meas_noise_m * p.meas_noise_m;
  M2 pm = detail::eye(1e-6);
  double k0 = 0.0;
  double k1 = 0.0;
  for (int it = 0; it < 200000; ++it) {
    const M2 pp0 = detail::mul_bt(detail::mul(phi, pm), phi);
    M2 pp{};
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) pp.m[i][j] = pp0.m[i][j] + q.m[i][j];
    const double den = pp.m[0][0] + r;
    const double kn0 = pp.m[0][0] / den;
    const double kn1 = pp.m[1][0] / den;
    M2 ikc = detail::eye(1.0);
    ikc.m[0][0] -= kn0;
    ikc.m[1][0] -= kn1;
    pm = detail::mul(ikc, pp);
    // pm = 0.5 * (pm + pm^T) as Eigen evaluates it in place, column by column
    pm.m[0][0] = 0.5 * (pm.m[0][0] + pm.m[0][0]);
    pm.m[1][0] = 0.5 * (pm.m[1][0] + pm.m[0][1]);
    pm.m[0][1] = 0.5 * (pm.m[0][1] + pm.m[1][0]);
    pm.m[1][1] = 0.5 * (pm.m[1][1] + pm.m[1][1]);
    const double dk = detail::cabs(kn0 - k0) + detail::cabs(kn1 - k1) * p.period_s;
    k0 = kn0;
    k1 = kn1;
    if (it > 10 && dk < 1e-13) {
      d.gain[0] = k0;
      d.gain[1] = k1;
      d.ok = k0 == k0 && k1 == k1 && detail::cabs(k0) < 1e300 && detail::cabs(k1) < 1e300;
      return d;
    }
  }
  d.gain[0] = k0;
  d.gain[1] = k1;
  return d;
}

/// design_estimator_scalar from the controller's parameters (constexpr for every family).
template <class S>
constexpr ScalarEstimatorDesign design_estimator_scalar(const ArmParams<S>& arm, const EstimatorParams<S>& p) {
  auto d = [](auto v) constexpr -> double {
    if constexpr (fx::is_fixed_v<decltype(v)>) {
      return detail::ldexp_exact(static_cast<double>(v.raw()), decltype(v)::kExponent);
    } else {
      return static_cast<double>(v);
    }
  };
  EstimatorParams<double> pd{};
  pd.period_s = d(p.period_s);
  pd.force_noise_N = d(p.force_noise_N);
  pd.meas_noise_m = d(p.meas_noise_m);
  pd.gain_x = d(p.gain_x);
  pd.gain_v_1_s = d(p.gain_v_1_s);
  return design_estimator_scalar(d(base_inertia_kg(arm)), d(arm.base_stiffness_N_m), d(arm.base_damping_Ns_m), pd);
}

/// v converted to quantity Q: from_double's rounding (nearest, ties away from zero),
/// constexpr, for values inside Q's range.
template <class Q>
constexpr Q constexpr_from_double(double v) {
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

template <class S>
class BaseEstimator {
 public:
  /// Computes the discrete model and the gain (in double, design_estimator). Returns
  /// false if the Riccati iteration did not converge or the parameters are not usable
  /// (non-positive period / mass).
  bool init(const ArmParams<S>& arm, const EstimatorParams<S>& p) { return init(design_estimator(arm, p)); }
  /// Takes a design's constants, each converted to its quantity (from_double). Returns d.ok.
  bool init(const EstimatorDesign& d) {
    phi00_ = from_double<Unit_1<S>>(d.phi(0, 0));
    phi01_ = from_double<EstPhi01_s<S>>(d.phi(0, 1));
    phi10_ = from_double<EstPhi10_1_s<S>>(d.phi(1, 0));
    phi11_ = from_double<Unit_1<S>>(d.phi(1, 1));
    gamma0_ = from_double<EstGamma0_s2<S>>(d.gamma(0));
    gamma1_ = from_double<EstGamma1_s<S>>(d.gamma(1));
    gain_x_ = from_double<Unit_1<S>>(d.gain(0));
    gain_v_ = from_double<EstGainV_1_s<S>>(d.gain(1));
    hb_ = from_double<Mass_kg<S>>(d.base_inertia_kg);
    kb_ = from_double<Stiffness_N_m<S>>(d.base_stiffness_N_m);
    db_ = from_double<Damping_Ns_m<S>>(d.base_damping_Ns_m);
    return d.ok;
  }

  /// The same from a ScalarEstimatorDesign, constexpr (see design_estimator_scalar).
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
      const BaseAccel_m_s2<S> u = quotient<BaseAccel_m_s2<S>>(-force_last_N, hb_);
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
    e.accel_m_s2 = quotient<BaseAccel_m_s2<S>>(F(F(F(-F(kb_ * x_)) - F(db_ * v_)) - force_now_N), hb_);
    return e;
  }

  // The design's constants (double and float: the matrices the update multiplies).
  // (Member templates, so that an explicit instantiation for a fixed-point family does not
  // instantiate them.)
  template <class T = S>
    requires std::is_arithmetic_v<T>
  [[nodiscard]] Vec2<T> gain() const {
    return Vec2<T>(gain_x_, gain_v_);
  }
  template <class T = S>
    requires std::is_arithmetic_v<T>
  [[nodiscard]] Mat2<T> phi() const {
    Mat2<T> m;
    m << phi00_, phi01_, phi10_, phi11_;
    return m;
  }
  template <class T = S>
    requires std::is_arithmetic_v<T>
  [[nodiscard]] Vec2<T> gamma() const {
    return Vec2<T>(gamma0_, gamma1_);
  }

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
  Stiffness_N_m<S> kb_ = Stiffness_N_m<S>(0);
  Damping_Ns_m<S> db_ = Damping_Ns_m<S>(0);
  bool started_ = false;
};

/// Imposed force w_m = h_bm qdd + hdot_bm qdot at a model state.
template <class S>
Force_N<S> imposed_force_N(const ModelTerms<S>& m, const Vec3<JointAccel_rad_s2<S>>& qdd) {
  return Force_N<S>(Force_N<S>(m.h_bm.dot(qdd.transpose())) + m.h_bm_dot_qd);
}

}  // namespace flexarm::fw
