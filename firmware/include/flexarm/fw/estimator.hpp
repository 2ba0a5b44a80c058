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

namespace flexarm::fw {

template <class S>
struct EstimatorParams {
  S period_s = S(1e-3);           ///< sample period (one control cycle)
  S force_noise_N = S(1e-3);      ///< sigma_w: unmodelled base force per sample
  S meas_noise_m = S(2.8867513459481287e-10);  ///< sigma_y: 1 nm / sqrt(12)
  /// Explicit gains [l_x, l_v] (l_v in 1/s); used instead of the Kalman gain if l_x > 0.
  S gain_x = S(0);
  S gain_v_1_s = S(0);
};

template <class S>
struct BaseEstimate {
  S deflection_m = S(0);
  S velocity_m_s = S(0);
  S accel_m_s2 = S(0);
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

template <class S>
class BaseEstimator {
 public:
  /// Computes the discrete model and the gain (in double, design_estimator). Returns
  /// false if the Riccati iteration did not converge or the parameters are not usable
  /// (non-positive period / mass).
  bool init(const ArmParams<S>& arm, const EstimatorParams<S>& p) { return init(design_estimator(arm, p)); }
  /// Takes a design's constants, converted to S (from_double). Returns d.ok.
  bool init(const EstimatorDesign& d) {
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 2; ++j) phi_(i, j) = from_double<S>(d.phi(i, j));
      gamma_(i) = from_double<S>(d.gamma(i));
      gain_(i) = from_double<S>(d.gain(i));
    }
    hb_ = from_double<S>(d.base_inertia_kg);
    kb_ = from_double<S>(d.base_stiffness_N_m);
    db_ = from_double<S>(d.base_damping_Ns_m);
    return d.ok;
  }

  /// Starts at a measured deflection, at rest.
  void reset(S deflection_m) {
    z_ = Vec2<S>(deflection_m, S(0));
    started_ = true;
  }
  [[nodiscard]] bool started() const { return started_; }

  /// One sample. force_last_N: mean imposed force w_m over the interval that just ended;
  /// force_now_N: w_m acting from this sample on. have_meas false (gauge frame missing):
  /// prediction only.
  BaseEstimate<S> update(bool have_meas, S deflection_m, S force_last_N, S force_now_N) {
    if (!started_) reset(have_meas ? deflection_m : S(0));
    else {
      z_ = phi_ * z_ + gamma_ * (-force_last_N / hb_);
      if (have_meas) z_ += gain_ * (deflection_m - z_(0));
    }
    BaseEstimate<S> e{};
    e.deflection_m = z_(0);
    e.velocity_m_s = z_(1);
    e.accel_m_s2 = (-kb_ * z_(0) - db_ * z_(1) - force_now_N) / hb_;
    return e;
  }

  [[nodiscard]] const Vec2<S>& gain() const { return gain_; }
  [[nodiscard]] const Mat2<S>& phi() const { return phi_; }
  [[nodiscard]] const Vec2<S>& gamma() const { return gamma_; }

 private:
  Mat2<S> phi_ = Mat2<S>::Identity();
  Vec2<S> gamma_ = Vec2<S>::Zero();
  Vec2<S> gain_ = Vec2<S>::Zero();
  Vec2<S> z_ = Vec2<S>::Zero();
  S hb_ = S(1);
  S kb_ = S(0);
  S db_ = S(0);
  bool started_ = false;
};

/// Imposed force w_m = h_bm qdd + hdot_bm qdot at a model state.
template <class S>
S imposed_force_N(const ModelTerms<S>& m, const Vec3<S>& qdd) {
  return m.h_bm.dot(qdd.transpose()) + m.h_bm_dot_qd;
}

}  // namespace flexarm::fw
