// Model of the planar 3R arm on a base translating along x (paper Fig. 1, Table I).
// Pure functions of (params, q, qdot). Conventions (docs/interpretation.md):
//  - q1 measured from +x (the base deflection axis), counter-clockwise; q2, q3 relative.
//  - Positions are relative to joint 1, which sits on the base at (x_b, 0).
//  - h_bm = d(m_tot x_CoM)/dq; A = [J_e; h_bm]; k = J_e.row(0) x J_e.row(1) spans ker J_e
//    and h_bm . k = det A.
#pragma once

#include <array>

#include "flexarm/fw/params.hpp"
#include "flexarm/fw/types.hpp"

namespace flexarm::fw {

/// Rigid body of link j as derived from Table I (see ArmParams).
template <class S>
struct LinkBody {
  S mass_kg;
  S com_m;                 ///< CoM distance from joint j along the link
  S inertia_com_kgm2;      ///< about the CoM (parallel-axis theorem from I_j)
};

template <class S>
constexpr LinkBody<S> link_body(const ArmParams<S>& p, int j) {
  const S m = p.rod_mass_kg[j] + p.distal_mass_kg[j];
  const S c = (p.rod_mass_kg[j] * p.rod_com_m[j] + p.distal_mass_kg[j] * p.length_m[j]) / m;
  return {m, c, p.inertia_about_joint_kgm2[j] - m * c * c};
}

template <class S>
constexpr S arm_mass_kg(const ArmParams<S>& p) {
  S m = S(0);
  for (int j = 0; j < 3; ++j) m += p.rod_mass_kg[j] + p.distal_mass_kg[j];
  return m;
}

/// H_b: base + arm mass seen by the base translation.
template <class S>
constexpr S base_inertia_kg(const ArmParams<S>& p) { return p.base_mass_kg + arm_mass_kg(p); }

/// Everything the control law needs at one state, computed once per cycle.
template <class S>
struct ModelTerms {
  Vec2<S> tip_m;           ///< tip position relative to joint 1
  Mat23<S> je;             ///< tip Jacobian J_e
  Vec2<S> je_dot_qd;       ///< Jdot_e qdot
  S com_x_m;               ///< arm CoM x relative to joint 1
  Row3<S> h_bm;            ///< coupling row, m_tot J_cx
  S h_bm_dot_qd;           ///< hdot_bm qdot
  Mat3<S> hm;              ///< arm inertia matrix H_m
  Vec3<S> cm;              ///< Coriolis/centrifugal c_m (independent of base motion)
  S hb;                    ///< H_b
  S m_tot;                 ///< arm mass
  S det_a;                 ///< det [J_e; h_bm]
  Vec3<S> kernel;          ///< k = J_e.row(0) x J_e.row(1)
  S coupling_momentum_Ns;  ///< l_m = h_bm qdot (= m_tot v_cx, CoM speed relative to base)
};

namespace detail {
template <class S> Vec2<S> dir(S th) { return {math::cos(th), math::sin(th)}; }
template <class S> Vec2<S> perp(const Vec2<S>& v) { return {-v.y(), v.x()}; }
}  // namespace detail

/// Tip position relative to joint 1 (forward kinematics only).
template <class S>
Vec2<S> tip_position(const ArmParams<S>& p, const Vec3<S>& q) {
  S th = S(0);
  Vec2<S> x = Vec2<S>::Zero();
  for (int j = 0; j < 3; ++j) {
    th += q[j];
    x += p.length_m[j] * detail::dir(th);
  }
  return x;
}

template <class S>
ModelTerms<S> compute_model(const ArmParams<S>& p, const Vec3<S>& q, const Vec3<S>& qd) {
  ModelTerms<S> m{};
  std::array<S, 3> th{};   // absolute angles
  std::array<S, 3> om{};   // absolute angular speeds
  S a = S(0);
  S w = S(0);
  for (int j = 0; j < 3; ++j) {
    a += q[j];
    w += qd[j];
    th[j] = a;
    om[j] = w;
  }
  std::array<Vec2<S>, 4> joint{};   // joint positions, joint[3] = tip
  std::array<Vec2<S>, 4> jvp{};     // velocity-product accelerations of those points
  joint[0] = Vec2<S>::Zero();
  jvp[0] = Vec2<S>::Zero();
  for (int j = 0; j < 3; ++j) {
    const Vec2<S> e = detail::dir(th[j]);
    joint[j + 1] = joint[j] + p.length_m[j] * e;
    jvp[j + 1] = jvp[j] - p.length_m[j] * om[j] * om[j] * e;
  }
  m.tip_m = joint[3];
  m.je_dot_qd = jvp[3];
  for (int i = 0; i < 3; ++i) m.je.col(i) = detail::perp<S>(joint[3] - joint[i]);

  m.hm.setZero();
  m.cm.setZero();
  m.h_bm.setZero();
  m.h_bm_dot_qd = S(0);
  m.com_x_m = S(0);
  m.m_tot = S(0);
  for (int j = 0; j < 3; ++j) {
    const LinkBody<S> b = link_body(p, j);
    const Vec2<S> e = detail::dir(th[j]);
    const Vec2<S> com = joint[j] + b.com_m * e;
    const Vec2<S> com_vp = jvp[j] - b.com_m * om[j] * om[j] * e;
    Mat23<S> jc = Mat23<S>::Zero();
    for (int i = 0; i <= j; ++i) jc.col(i) = detail::perp<S>(com - joint[i]);
    Row3<S> jw = Row3<S>::Zero();
    for (int i = 0; i <= j; ++i) jw[i] = S(1);
    m.hm += b.mass_kg * jc.transpose() * jc + b.inertia_com_kgm2 * jw.transpose() * jw;
    m.cm += b.mass_kg * jc.transpose() * com_vp;   // planar: no omega x I omega term
    m.h_bm += b.mass_kg * jc.row(0);
    m.h_bm_dot_qd += b.mass_kg * com_vp.x();
    m.com_x_m += b.mass_kg * com.x();
    m.m_tot += b.mass_kg;
  }
  m.com_x_m /= m.m_tot;
  m.hb = p.base_mass_kg + m.m_tot;
  const Vec3<S> r0(m.je(0, 0), m.je(0, 1), m.je(0, 2));
  const Vec3<S> r1(m.je(1, 0), m.je(1, 1), m.je(1, 2));
  m.kernel = r0.cross(r1);
  m.det_a = m.h_bm.dot(m.kernel.transpose());
  m.coupling_momentum_Ns = m.h_bm.dot(qd.transpose());
  return m;
}

/// Full generalized mass matrix over (x_b, q1, q2, q3): [[H_b, h_bm], [h_bm^T, H_m]].
template <class S>
Eigen::Matrix<S, 4, 4> full_mass_matrix(const ModelTerms<S>& m) {
  Eigen::Matrix<S, 4, 4> M;
  M(0, 0) = m.hb;
  M.template block<1, 3>(0, 1) = m.h_bm;
  M.template block<3, 1>(1, 0) = m.h_bm.transpose();
  M.template block<3, 3>(1, 1) = m.hm;
  return M;
}

/// Velocity-product (bias) forces over (x_b, q): [hdot_bm qdot; c_m] (no gravity: the
/// arm moves in a horizontal plane).
template <class S>
Eigen::Matrix<S, 4, 1> full_bias(const ModelTerms<S>& m) {
  Eigen::Matrix<S, 4, 1> c;
  c[0] = m.h_bm_dot_qd;
  c.template tail<3>() = m.cm;
  return c;
}

/// Kinetic energy of base + arm.
template <class S>
S kinetic_energy_J(const ModelTerms<S>& m, S vb_m_s, const Vec3<S>& qd) {
  return S(0.5) * m.hb * vb_m_s * vb_m_s + vb_m_s * m.h_bm.dot(qd.transpose()) +
         S(0.5) * qd.dot(m.hm * qd);
}

/// Right pseudoinverse of the 2x3 Jacobian, J^T (J J^T)^-1, explicit 2x2 inverse.
/// Returns false (and zero) when J J^T is singular (kinematic singularity).
template <class S>
bool right_pinv(const Mat23<S>& j, Mat32<S>& out) {
  const Mat2<S> g = j * j.transpose();
  const S det = g(0, 0) * g(1, 1) - g(0, 1) * g(1, 0);
  if (!(math::abs(det) > S(0))) {
    out.setZero();
    return false;
  }
  Mat2<S> gi;
  gi << g(1, 1) / det, -g(0, 1) / det, -g(1, 0) / det, g(0, 0) / det;
  out = j.transpose() * gi;
  return true;
}

}  // namespace flexarm::fw
