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
// L: steady-state Kalman gain, iterated from the discrete Riccati equation at init().
// Noise model (the documented gain choice, docs/hil.md "Estimator"):
//   measurement: the 1 nm quantisation, sigma_y = 1 nm / sqrt(12) = 2.9e-10 m;
//   process: an unmodelled base force of sigma_w per sample (default 1 mN: the reaction
//   force error from qdd != qdd_ref and the quantised joint feedback).
// Heap-free, exception-free; fixed-size Eigen only.
#pragma once

#include "flexarm/fw/model.hpp"
#include "flexarm/fw/params.hpp"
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

template <class S>
class BaseEstimator {
 public:
  /// Computes the discrete model and the gain. Returns false if the Riccati iteration did
  /// not converge or the parameters are not usable (non-positive period / mass).
  bool init(const ArmParams<S>& arm, const EstimatorParams<S>& p) {
    hb_ = base_inertia_kg(arm);
    kb_ = arm.base_stiffness_N_m;
    db_ = arm.base_damping_Ns_m;
    if (!(S(0) < p.period_s) || !(S(0) < hb_)) return false;
    Mat2<S> a;
    a << S(0), S(1), -kb_ / hb_, -db_ / hb_;
    // Phi = sum (A dt)^n / n!, Gamma = sum A^n dt^(n+1) / (n+1)! [0; 1]; |A dt| ~ 0.013.
    Mat2<S> term = Mat2<S>::Identity();
    Mat2<S> phi = Mat2<S>::Identity();
    Mat2<S> gam = Mat2<S>::Identity() * p.period_s;
    for (int n = 1; n < 12; ++n) {
      term = term * a * p.period_s / S(n);
      phi += term;
      gam += term * p.period_s / S(n + 1);
    }
    phi_ = phi;
    gamma_ = gam * Vec2<S>(S(0), S(1));
    if (S(0) < p.gain_x) {
      gain_ = Vec2<S>(p.gain_x, p.gain_v_1_s);
      return true;
    }
    // Steady-state Kalman gain: process noise enters as an acceleration u = w / H_b.
    const S su = p.force_noise_N / hb_;
    const Mat2<S> q = (gamma_ * gamma_.transpose()) * (su * su);
    const S r = p.meas_noise_m * p.meas_noise_m;
    Mat2<S> pm = Mat2<S>::Identity() * S(1e-6);
    Vec2<S> k = Vec2<S>::Zero();
    for (int it = 0; it < 200000; ++it) {
      const Mat2<S> pp = phi_ * pm * phi_.transpose() + q;
      const Vec2<S> kn = pp.col(0) / (pp(0, 0) + r);
      Mat2<S> ikc = Mat2<S>::Identity();
      ikc(0, 0) -= kn(0);
      ikc(1, 0) -= kn(1);
      pm = ikc * pp;
      pm = S(0.5) * (pm + pm.transpose());
      const S dk = math::abs(kn(0) - k(0)) + math::abs(kn(1) - k(1)) * p.period_s;
      k = kn;
      if (it > 10 && dk < S(1e-13)) {
        gain_ = k;
        return math::isfinite(k(0)) && math::isfinite(k(1));
      }
    }
    gain_ = k;
    return false;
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
