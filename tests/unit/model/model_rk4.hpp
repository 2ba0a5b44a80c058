// Test-only RK4 integrator of the controller's own model (not the plant: the plant is
// MuJoCo, plant_sim/). Used for the model's energy and momentum identities.
#pragma once

#include <Eigen/Dense>

#include "flexarm/fw/model.hpp"

namespace flexarm::test {

struct FullState {
  double xb = 0, vb = 0;
  fw::Vec3<double> q = fw::Vec3<double>::Zero(), qd = fw::Vec3<double>::Zero();
};

struct Deriv {
  double dx, dv;
  fw::Vec3<double> dq, dqd;
};

/// Generalized accelerations (x_b, q) of the model under joint torque tau.
inline Eigen::Vector4d model_accel(const fw::ArmParams<double>& p, const FullState& s, const fw::Vec3<double>& tau) {
  const auto m = fw::compute_model(p, s.q, s.qd);
  const Eigen::Matrix4d M = fw::full_mass_matrix(m);
  Eigen::Vector4d f;
  f[0] = -p.base_stiffness_N_m * s.xb - p.base_damping_Ns_m * s.vb - m.h_bm_dot_qd;
  for (int i = 0; i < 3; ++i) f[i + 1] = tau[i] - p.joint_damping_Nms_rad[i] * s.qd[i] - m.cm[i];
  return M.ldlt().solve(f);
}

inline FullState rk4_step(const fw::ArmParams<double>& p, const FullState& s, const fw::Vec3<double>& tau, double h) {
  auto f = [&](const FullState& x) {
    const Eigen::Vector4d a = model_accel(p, x, tau);
    return Deriv{x.vb, a[0], x.qd, a.tail<3>()};
  };
  auto add = [](const FullState& x, const Deriv& d, double k) {
    FullState y = x;
    y.xb += k * d.dx;
    y.vb += k * d.dv;
    y.q += k * d.dq;
    y.qd += k * d.dqd;
    return y;
  };
  const Deriv k1 = f(s);
  const Deriv k2 = f(add(s, k1, h / 2));
  const Deriv k3 = f(add(s, k2, h / 2));
  const Deriv k4 = f(add(s, k3, h));
  FullState y = s;
  y.xb += h / 6 * (k1.dx + 2 * k2.dx + 2 * k3.dx + k4.dx);
  y.vb += h / 6 * (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv);
  y.q += h / 6 * (k1.dq + 2 * k2.dq + 2 * k3.dq + k4.dq);
  y.qd += h / 6 * (k1.dqd + 2 * k2.dqd + 2 * k3.dqd + k4.dqd);
  return y;
}

}  // namespace flexarm::test
