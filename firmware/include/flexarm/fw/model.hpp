// Model of the planar 3R arm on a base translating along x (paper Fig. 1, Table I).
// Pure functions of (params, q, qdot). Conventions (docs/interpretation.md):
//  - q1 measured from +x (the base deflection axis), counter-clockwise; q2, q3 relative.
//  - Positions are relative to joint 1, which sits on the base at (x_b, 0).
//  - h_bm = d(m_tot x_CoM)/dq; A = [J_e; h_bm]; k = J_e.row(0) x J_e.row(1) spans ker J_e
//    and h_bm . k = det A.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "flexarm/fw/params.hpp"
#include "flexarm/fw/quantity.hpp"
#include "flexarm/fw/types.hpp"

namespace flexarm::fw {

/// Rigid body of link j as derived from Table I (see ArmParams).
template <class S> struct LinkBody {
  Mass_kg<S> mass_kg;
  Position_m<S> com_m;               ///< CoM distance from joint j along the link
  Inertia_kgm2<S> inertia_com_kgm2;  ///< about the CoM (parallel-axis theorem from I_j)
};

template <class S> constexpr LinkBody<S> link_body(const ArmParams<S>& p, int j) {
  const Mass_kg<S> m = Mass_kg<S>(p.rod_mass_kg[j] + p.distal_mass_kg[j]);
  const Position_m<S> c = quotient<Position_m<S>>(
      Coupling_kgm<S>(p.rod_mass_kg[j] * p.rod_com_m[j] + p.distal_mass_kg[j] * p.length_m[j]), m);
  return {m, c, Inertia_kgm2<S>(p.inertia_about_joint_kgm2[j] - Inertia_kgm2<S>(Coupling_kgm<S>(m * c) * c))};
}

/// A divisor known in advance (a parameter: the arm mass, H_b). Fixed point: its
/// reciprocal as a 31-bit mantissa r = round(2^k / |d.raw|) in [2^30, 2^31] (one 64-bit
/// division, when it is made), so that a / d is the exact product a.raw * r and one
/// rounding shift instead of a 64-bit division per use: error <= 0.5 LSB of the result
/// plus |a / d| * 2^-30 relative (docs/fixed-point.md "Precomputed reciprocals");
/// saturation is flagged as in fx::quotient, a zero divisor takes fx::quotient's path.
/// double and float: the divisor only, the division stays (bit-identical).
template <class D> struct Reciprocal {
  D divisor{};
  std::int64_t mantissa = 0;  ///< fixed point: r (0: divide instead)
  int shift = 0;              ///< fixed point: k
};

template <class D> constexpr Reciprocal<D> make_reciprocal(D d) {
  Reciprocal<D> r{};
  r.divisor = d;
  if constexpr (fx::is_fixed_v<D>) {
    static_assert(std::is_same_v<typename D::rep_type, std::int32_t>, "make_reciprocal: a 32-bit format");
    const auto mag = static_cast<std::uint64_t>(d.raw() < 0 ? -static_cast<std::int64_t>(d.raw()) : d.raw());
    if (mag == 0) return r;
    const int bits = 64 - std::countl_zero(mag);  // 2^(bits-1) <= mag < 2^bits
    const int k = bits + 30;                      // 2^30 < 2^k / mag <= 2^31
    // (2^k + mag / 2) / mag: mag <= 2^31 and the quotient < 2^32, so one inline 64/32
    // division (fx::detail::div_64_32) gives it exactly, not the library's 64/64 one.
    const std::uint64_t n = (std::uint64_t{1} << k) + mag / 2U;
    std::uint32_t rem = 0;
    const std::uint64_t q = fx::detail::div_64_32(static_cast<std::uint32_t>(n >> 32), static_cast<std::uint32_t>(n),
                                                  static_cast<std::uint32_t>(mag), rem);
    r.mantissa = d.raw() < 0 ? -static_cast<std::int64_t>(q) : static_cast<std::int64_t>(q);
    r.shift = k;
  }
  return r;
}

/// a / d as quantity T (d given by its Reciprocal): fixed point by the product above,
/// double and float by the division (quotient).
template <class T, class A, class D> constexpr T divide(A a, const Reciprocal<D>& d) {
  if constexpr (fx::is_fixed_v<T>) {
    static_assert(std::is_same_v<typename A::rep_type, std::int32_t>, "divide: a 32-bit dividend");
    if (d.mantissa == 0) return fx::quotient<T>(a, d.divisor);
    // raw_T = a.raw * 2^Ea / (d.raw * 2^Ed) * 2^-ET = a.raw * r * 2^(Ea - Ed - ET - k)
    const int e = A::kExponent - D::kExponent - T::kExponent - d.shift;
    return T::from_raw(fx::detail::saturate<typename T::rep_type>(
        fx::detail::rescale(static_cast<std::int64_t>(a.raw()) * d.mantissa, e)));
  } else {
    return quotient<T>(a, d.divisor);
  }
}

/// The three link bodies and the arm mass: functions of the parameters only (a quotient
/// each), so a cycle computes them once (Cycle's constructor) instead of in every
/// compute_model call.
template <class S> struct LinkBodies {
  std::array<LinkBody<S>, 3> link{};
  Mass_kg<S> m_tot = Mass_kg<S>(0);    ///< sum of the link masses, in link order
  Reciprocal<Mass_kg<S>> inv_m_tot{};  ///< divisions by m_tot
  constexpr const LinkBody<S>& operator[](std::size_t j) const { return link[j]; }
};
template <class S> constexpr LinkBodies<S> link_bodies(const ArmParams<S>& p) {
  LinkBodies<S> b{};
  b.link = {link_body(p, 0), link_body(p, 1), link_body(p, 2)};
  for (const LinkBody<S>& l : b.link) b.m_tot = Mass_kg<S>(b.m_tot + l.mass_kg);
  b.inv_m_tot = make_reciprocal(b.m_tot);
  return b;
}

template <class S> constexpr Mass_kg<S> arm_mass_kg(const ArmParams<S>& p) {
  Mass_kg<S> m = Mass_kg<S>(0);
  for (int j = 0; j < 3; ++j) m = Mass_kg<S>(m + Mass_kg<S>(p.rod_mass_kg[j] + p.distal_mass_kg[j]));
  return m;
}

/// H_b: base + arm mass seen by the base translation.
template <class S> constexpr Mass_kg<S> base_inertia_kg(const ArmParams<S>& p) {
  return Mass_kg<S>(p.base_mass_kg + arm_mass_kg(p));
}

/// Everything the control law needs at one state, computed once per cycle.
template <class S> struct ModelTerms {
  Vec2<Position_m<S>> tip_m;            ///< tip position relative to joint 1
  Mat23<Position_m<S>> je;              ///< tip Jacobian J_e
  Vec2<PointAccel_m_s2<S>> je_dot_qd;   ///< Jdot_e qdot
  Position_m<S> com_x_m;                ///< arm CoM x relative to joint 1
  Row3<Coupling_kgm<S>> h_bm;           ///< coupling row, m_tot J_cx
  Force_N<S> h_bm_dot_qd;               ///< hdot_bm qdot
  Mat3<Inertia_kgm2<S>> hm;             ///< arm inertia matrix H_m
  Vec3<Torque_Nm<S>> cm;                ///< Coriolis/centrifugal c_m (independent of base motion)
  Mass_kg<S> hb;                        ///< H_b
  Mass_kg<S> m_tot;                     ///< arm mass
  Reciprocal<Mass_kg<S>> inv_m_tot;     ///< divisions by m_tot (LinkBodies::inv_m_tot)
  DetA_kgm3<S> det_a;                   ///< det [J_e; h_bm]
  Vec3<Kernel_m2<S>> kernel;            ///< k = J_e.row(0) x J_e.row(1)
  Momentum_Ns<S> coupling_momentum_Ns;  ///< l_m = h_bm qdot (= m_tot v_cx, CoM speed relative to base)
};

namespace detail {
template <class S> Vec2<Unit_1<S>> dir(Angle_rad<S> th) {
  if constexpr (kIsFixed<S>) {
    fx::Trig s;
    fx::Trig c;
    fx::sincos(th, s, c);
    return {Unit_1<S>(c), Unit_1<S>(s)};
  } else if constexpr (std::is_same_v<S, float>) {
    float s = 0.0f;
    float c = 0.0f;
    math::sincos(th, s, c);  // one reduction; the same bits as math::cos, math::sin
    return {Unit_1<S>(c), Unit_1<S>(s)};
  } else {
    return {Unit_1<S>(math::cos(th)), Unit_1<S>(math::sin(th))};
  }
}
template <class T> Vec2<T> perp(const Vec2<T>& v) { return {-v.y(), v.x()}; }
}  // namespace detail

/// Tip position relative to joint 1 (forward kinematics only).
template <class S> Vec2<Position_m<S>> tip_position(const ArmParams<S>& p, const Vec3<Angle_rad<S>>& q) {
  using P = Position_m<S>;
  Angle_rad<S> th = Angle_rad<S>(0);
  Vec2<P> x = Vec2<P>::Zero();
  for (int j = 0; j < 3; ++j) {
    th = Angle_rad<S>(th + q[j]);
    x = (x + p.length_m[j] * detail::dir<S>(th)).template cast<P>();
  }
  return x;
}

/// compute_model with the link bodies given (bodies == link_bodies(p): the same result).
template <class S>
FLEXARM_FLATTEN ModelTerms<S> compute_model(const ArmParams<S>& p, const LinkBodies<S>& bodies,
                                            const Vec3<Angle_rad<S>>& q, const Vec3<Rate_rad_s<S>>& qd) {
  using P = Position_m<S>;
  using PA = PointAccel_m_s2<S>;
  using U = Unit_1<S>;
  using V = TipVelocity_m_s<S>;
  using C = Coupling_kgm<S>;
  // Every member is assigned below (no value-initialisation: it was a memset per call).
  ModelTerms<S> m;
  std::array<Rate_rad_s<S>, 3> om;  // absolute angular speeds
  std::array<Vec2<U>, 3> e;         // link directions
  Angle_rad<S> a = Angle_rad<S>(0);
  Rate_rad_s<S> w = Rate_rad_s<S>(0);
  // The loops are unrolled (GCC -O2 keeps them otherwise, with their index arithmetic).
#pragma GCC unroll 3
  for (int j = 0; j < 3; ++j) {
    a = Angle_rad<S>(a + q[j]);
    w = Rate_rad_s<S>(w + qd[j]);
    om[j] = w;
    e[j] = detail::dir<S>(a);
  }
  std::array<Vec2<P>, 4> joint;  // joint positions, joint[3] = tip
  std::array<Vec2<PA>, 4> jvp;   // velocity-product accelerations of those points
  joint[0] = Vec2<P>::Zero();
  jvp[0] = Vec2<PA>::Zero();
#pragma GCC unroll 3
  for (int j = 0; j < 3; ++j) {
    joint[j + 1] = (joint[j] + p.length_m[j] * e[j]).template cast<P>();
    const PA lw2 = PA(V(p.length_m[j] * om[j]) * om[j]);
    jvp[j + 1] = (jvp[j] - lw2 * e[j]).template cast<PA>();
  }
  m.tip_m = joint[3];
  m.je_dot_qd = jvp[3];
  Mat23<P> je;  // stored into m once; the kernel below reads the local
#pragma GCC unroll 3
  for (int i = 0; i < 3; ++i) je.col(i) = detail::perp<P>(joint[3] - joint[i]);
  m.je = je;

  // Fixed point: H_m and c_m summed over the links in the exact int64 formats of their
  // terms and rounded once at the end (H_m's upper triangle, mirrored: symmetric by
  // construction); docs/fixed-point.md "Link sums". double and float accumulate in the
  // stored quantities, with the same operations in the same order as the matrix form.
  constexpr bool kLinkSums = kIsFixed<S>;
  // double and float: each H_m and c_m entry starts at its first link (j = max(i, k) for
  // H_m(i, k), j = i for c_m(i)) as 0 + term, the same bits as the zero fill and the sum
  // (0 + term is not folded: it is +0 for a term -0), without the fill (a memset of H_m).
  // h_bm, hdot_bm qdot and the mass moment stay per-link sums in every scalar: in int64
  // they moved the fixed-point torque on the fig7 trace from 3 to 14 LSB of the double
  // one at most (a neighbourhood decision a cycle apart; docs/fixed-point.md "Link sums").
  // The sums in locals, stored into m once at the end (each partial sum stored to m was
  // a store per term: GCC keeps them, m might alias the parameters).
  Row3<C> h_bm = Row3<C>::Zero();
  Force_N<S> h_bm_dot_qd = Force_N<S>(0);
  C mass_moment_x = C(0);
  using I = Inertia_kgm2<S>;
  Mat3<I> hm;
  Vec3<Torque_Nm<S>> cm;
  using HmSum = decltype(C() * P());   // fixed: Q-63 in int64
  using CmSum = decltype(C() * PA());  // fixed: Q-59 in int64
  // Each sum starts with its first term (link k for H_m(i, k), link i for c_m(i)): the
  // same value as 0 + term in integer arithmetic, and no zero fill first.
  Mat3<HmSum> hm_sum;
  Vec3<CmSum> cm_sum;
#pragma GCC unroll 3
  for (int j = 0; j < 3; ++j) {
    const LinkBody<S>& b = bodies[static_cast<std::size_t>(j)];
    const Vec2<P> com = (joint[j] + b.com_m * e[j]).template cast<P>();
    const PA cw2 = PA(V(b.com_m * om[j]) * om[j]);
    const Vec2<PA> com_vp = (jvp[j] - cw2 * e[j]).template cast<PA>();
    // Link j's CoM Jacobian J_c (2 x 3) has nonzero columns i <= j only, its rotation
    // row is jw = [1 .. 1 0 ..]: H_m += m J_c^T J_c + I jw^T jw, c_m += m J_c^T a_vp,
    // h_bm += m J_c.row(0). Only the entries with i, k <= j are accumulated: every other
    // term is an exact +0 that leaves its (+0) entry unchanged, and each accumulated
    // entry has the same operations in the same order as the matrix form
    // (m J_c^T J_c)(i,k) = (m jc0i) jc0k + (m jc1i) jc1k, (I jw_i) jw_k = I.
    std::array<Vec2<P>, 3> jc;   // columns of J_c
    std::array<Vec2<C>, 3> mjc;  // columns of m J_c (rows of m J_c^T)
#pragma GCC unroll 3
    for (int i = 0; i <= j; ++i) {
      const auto k = static_cast<std::size_t>(i);
      jc[k] = detail::perp<P>(com - joint[i]);
      mjc[k] = (b.mass_kg * jc[k]).template cast<C>();
    }
#pragma GCC unroll 3
    for (int i = 0; i <= j; ++i) {
      const Vec2<C>& mi = mjc[static_cast<std::size_t>(i)];
#pragma GCC unroll 3
      for (int k = kLinkSums ? i : 0; k <= j; ++k) {
        const Vec2<P>& ck = jc[static_cast<std::size_t>(k)];
        if constexpr (kLinkSums) {
          const HmSum term = (mi.x() * ck.x() + mi.y() * ck.y()) + b.inertia_com_kgm2;
          hm_sum(i, k) = k == j ? term : hm_sum(i, k) + term;
        } else {
          const I term = I(I(mi.x() * ck.x() + mi.y() * ck.y()) + b.inertia_com_kgm2);
          hm(i, k) = I((i == j || k == j ? I(0) : hm(i, k)) + term);
        }
      }
      // planar: no omega x I omega term
      if constexpr (kLinkSums) {
        const CmSum term = mi.x() * com_vp.x() + mi.y() * com_vp.y();
        cm_sum[i] = i == j ? term : cm_sum[i] + term;
      } else {
        cm[i] = Torque_Nm<S>((i == j ? Torque_Nm<S>(0) : cm[i]) + (mi.x() * com_vp.x() + mi.y() * com_vp.y()));
      }
      h_bm[i] = C(h_bm[i] + b.mass_kg * jc[static_cast<std::size_t>(i)].x());
    }
    h_bm_dot_qd = Force_N<S>(h_bm_dot_qd + b.mass_kg * com_vp.x());
    mass_moment_x = C(mass_moment_x + b.mass_kg * com.x());
  }
  if constexpr (kLinkSums) {
#pragma GCC unroll 3
    for (int i = 0; i < 3; ++i) {
#pragma GCC unroll 3
      for (int k = i; k < 3; ++k) hm(i, k) = I(hm_sum(i, k));
#pragma GCC unroll 3
      for (int k = 0; k < i; ++k) hm(i, k) = hm(k, i);
      cm[i] = Torque_Nm<S>(cm_sum[i]);
    }
  }
  m.hm = hm;
  m.cm = cm;
  m.h_bm = h_bm;
  m.h_bm_dot_qd = h_bm_dot_qd;
  m.m_tot = bodies.m_tot;  // the same sum, in the same order
  m.inv_m_tot = bodies.inv_m_tot;
  m.com_x_m = divide<P>(mass_moment_x, m.inv_m_tot);
  m.hb = Mass_kg<S>(p.base_mass_kg + m.m_tot);
  const Vec3<P> r0(je(0, 0), je(0, 1), je(0, 2));
  const Vec3<P> r1(je(1, 0), je(1, 1), je(1, 2));
  // The null-space kernel of the 2x3 task Jacobian is the cross product of its rows:
  // that is what ties the law to three joints (fw::kJoints, one drive each: cycle_bus.hpp).
  static_assert(kJoints == 3, "the kernel of J_e as the cross product of its two rows needs three joints");
  const Vec3<Kernel_m2<S>> kernel = r0.cross(r1).template cast<Kernel_m2<S>>();
  m.kernel = kernel;
  m.det_a = DetA_kgm3<S>(h_bm.dot(kernel.transpose()));
  m.coupling_momentum_Ns = Momentum_Ns<S>(h_bm.dot(qd.transpose()));
  return m;
}

template <class S>
ModelTerms<S> compute_model(const ArmParams<S>& p, const Vec3<Angle_rad<S>>& q, const Vec3<Rate_rad_s<S>>& qd) {
  return compute_model(p, link_bodies(p), q, qd);
}

/// Full generalized mass matrix over (x_b, q1, q2, q3): [[H_b, h_bm], [h_bm^T, H_m]].
template <class S> Eigen::Matrix<S, 4, 4> full_mass_matrix(const ModelTerms<S>& m) {
  Eigen::Matrix<S, 4, 4> M;
  M(0, 0) = m.hb;
  M.template block<1, 3>(0, 1) = m.h_bm;
  M.template block<3, 1>(1, 0) = m.h_bm.transpose();
  M.template block<3, 3>(1, 1) = m.hm;
  return M;
}

/// Velocity-product (bias) forces over (x_b, q): [hdot_bm qdot; c_m] (no gravity: the
/// arm moves in a horizontal plane).
template <class S> Eigen::Matrix<S, 4, 1> full_bias(const ModelTerms<S>& m) {
  Eigen::Matrix<S, 4, 1> c;
  c[0] = m.h_bm_dot_qd;
  c.template tail<3>() = m.cm;
  return c;
}

/// Kinetic energy of base + arm.
template <class S> S kinetic_energy_J(const ModelTerms<S>& m, S vb_m_s, const Vec3<S>& qd) {
  return S(0.5) * m.hb * vb_m_s * vb_m_s + vb_m_s * m.h_bm.dot(qd.transpose()) + S(0.5) * qd.dot(m.hm * qd);
}

/// J J^T of a 2x3 Jacobian and its determinant: the first half of right_pinv, and its
/// test for a kinematic singularity (regular: det > 0).
template <class S> struct Gram {
  Mat2<Gram_m2<S>> g;
  GramDet_m4<S> det;
  [[nodiscard]] bool regular() const { return math::abs(det) > GramDet_m4<S>(0); }
};
template <class S> [[gnu::always_inline]] inline Gram<S> gram(const Mat23<Position_m<S>>& j) {
  using G = Gram_m2<S>;
  using GD = GramDet_m4<S>;
  Gram<S> r;
  r.g = (j * j.transpose()).template cast<G>();
  r.det = GD(r.g(0, 0) * r.g(1, 1) - r.g(0, 1) * r.g(1, 0));
  return r;
}

/// The second half: J^T (J J^T)^-1 from a regular Gram matrix of j (explicit 2x2 inverse).
template <class S>
[[gnu::always_inline]] inline void pinv_from_gram(const Mat23<Position_m<S>>& j, const Gram<S>& gr,
                                                  Mat32<Pinv_1_m<S>>& out) {
  using GD = GramDet_m4<S>;
  using GI = GramInv_1_m2<S>;
  const Mat2<Gram_m2<S>>& g = gr.g;
  Mat2<GI> gi;
  if constexpr (fx::is_fixed_v<GD>) {
    // Fixed point: one 64-bit division (the reciprocal) instead of four (see Reciprocal).
    const Reciprocal<GD> r = make_reciprocal(gr.det);
    gi << divide<GI>(g(1, 1), r), divide<GI>(-g(0, 1), r), divide<GI>(-g(1, 0), r), divide<GI>(g(0, 0), r);
  } else {
    gi << quotient<GI>(g(1, 1), gr.det), quotient<GI>(-g(0, 1), gr.det), quotient<GI>(-g(1, 0), gr.det),
        quotient<GI>(g(0, 0), gr.det);
  }
  out = (j.transpose() * gi).template cast<Pinv_1_m<S>>();
}

/// Right pseudoinverse of a 2x3 Jacobian (entries in m), J^T (J J^T)^-1, explicit 2x2
/// inverse. Returns false (and zero) when J J^T is singular (kinematic singularity).
template <class S> bool right_pinv(const Mat23<Position_m<S>>& j, Mat32<Pinv_1_m<S>>& out) {
  const Gram<S> g = gram<S>(j);
  if (!g.regular()) {
    out.setZero();
    return false;
  }
  pinv_from_gram<S>(j, g, out);
  return true;
}

}  // namespace flexarm::fw
