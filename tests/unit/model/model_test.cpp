// Model checks: Jacobians against finite differences, H_m symmetric positive definite,
// energy and momentum identities, the kernel vector and det A (paper eqs. (1)-(6), (13)).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "flexarm/fw/fixed_convert.hpp"
#include "flexarm/fw/model.hpp"
#include "flexarm/fw/params_convert.hpp"
#include "model_rk4.hpp"

namespace fw = flexarm::fw;
using flexarm::test::FullState;
using V3 = fw::Vec3<double>;

namespace {

const fw::ArmParams<double> kArm{};

std::vector<std::pair<V3, V3>> random_states(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ang(-2.5, 2.5);
  std::uniform_real_distribution<double> spd(-2.0, 2.0);
  std::vector<std::pair<V3, V3>> out;
  out.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) out.emplace_back(V3(ang(rng), ang(rng), ang(rng)), V3(spd(rng), spd(rng), spd(rng)));
  return out;
}

double com_x_times_mass(const V3& q) {
  return fw::compute_model(kArm, q, V3(V3::Zero())).com_x_m * fw::arm_mass_kg(kArm);
}

}  // namespace

TEST(Model, TableIMassesAndInitialTip) {
  EXPECT_NEAR(fw::arm_mass_kg(kArm), 0.74, 1e-12);
  EXPECT_NEAR(fw::base_inertia_kg(kArm), 1.14, 1e-12);
  const fw::ScenarioParams<double> sc{};
  const auto m = fw::compute_model(kArm, sc.q0_rad, V3(V3::Zero()));
  EXPECT_NEAR(m.tip_m.x(), 0.27057, 5e-6);
  EXPECT_NEAR(m.tip_m.y(), 0.09848, 5e-6);
  // paper-notes.md: |det A(q0)| = 6.815e-5 kg m^3.
  EXPECT_NEAR(std::abs(m.det_a), 6.815e-5, 5e-8);
}

TEST(Model, PrecomputedLinkBodiesGiveTheSameTerms) {
  // Cycle computes the link bodies once (fw::link_bodies); the result must be the same bits.
  const auto bodies = fw::link_bodies(kArm);
  for (const auto& [q, qd] :
       {std::pair{V3(0.3, -0.8, 1.2), V3(0.5, -1.0, 2.0)}, std::pair{V3(0.0, 0.35, 0.35), V3(0.0, 0.0, 0.0)}}) {
    const auto a = fw::compute_model(kArm, q, qd);
    const auto b = fw::compute_model(kArm, bodies, q, qd);
    EXPECT_EQ(a.hm, b.hm);
    EXPECT_EQ(a.cm, b.cm);
    EXPECT_EQ(a.h_bm, b.h_bm);
    EXPECT_EQ(a.h_bm_dot_qd, b.h_bm_dot_qd);
    EXPECT_EQ(a.com_x_m, b.com_x_m);
    EXPECT_EQ(a.m_tot, b.m_tot);
    EXPECT_EQ(a.hb, b.hb);
    EXPECT_EQ(a.det_a, b.det_a);
  }
  EXPECT_GT(bodies[0].mass_kg, 0.0);
}

TEST(Model, TipJacobianMatchesFiniteDifferences) {
  const double h = 1e-6;
  for (const auto& [q, qd] : random_states(200, 1)) {
    const auto m = fw::compute_model(kArm, q, qd);
    for (int i = 0; i < 3; ++i) {
      V3 dq = V3::Zero();
      dq[i] = h;
      const fw::Vec2<double> fd = (fw::tip_position(kArm, V3(q + dq)) - fw::tip_position(kArm, V3(q - dq))) / (2 * h);
      EXPECT_NEAR((m.je.col(i) - fd).norm(), 0.0, 1e-9);
    }
    // Jdot_e qdot: d/dt (J_e(q + t qdot) qdot) at t = 0.
    const auto mp = fw::compute_model(kArm, V3(q + h * qd), qd);
    const auto mm = fw::compute_model(kArm, V3(q - h * qd), qd);
    const fw::Vec2<double> jdq = (mp.je * qd - mm.je * qd) / (2 * h);
    EXPECT_NEAR((m.je_dot_qd - jdq).norm(), 0.0, 1e-7);
  }
}

TEST(Model, CouplingRowIsGradientOfMassWeightedCom) {
  const double h = 1e-6;
  for (const auto& [q, qd] : random_states(200, 2)) {
    const auto m = fw::compute_model(kArm, q, qd);
    for (int i = 0; i < 3; ++i) {
      V3 dq = V3::Zero();
      dq[i] = h;
      EXPECT_NEAR(m.h_bm[i], (com_x_times_mass(V3(q + dq)) - com_x_times_mass(V3(q - dq))) / (2 * h), 1e-9);
    }
    const auto mp = fw::compute_model(kArm, V3(q + h * qd), qd);
    const auto mm = fw::compute_model(kArm, V3(q - h * qd), qd);
    EXPECT_NEAR(m.h_bm_dot_qd, (mp.h_bm.dot(qd.transpose()) - mm.h_bm.dot(qd.transpose())) / (2 * h), 1e-7);
  }
}

TEST(Model, InertiaSymmetricPositiveDefiniteAndBiasFromLagrangian) {
  const double h = 1e-6;
  for (const auto& [q, qd] : random_states(200, 3)) {
    const auto m = fw::compute_model(kArm, q, qd);
    EXPECT_NEAR((m.hm - m.hm.transpose()).norm(), 0.0, 1e-15);
    const Eigen::Matrix4d M = fw::full_mass_matrix(m);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(M);
    EXPECT_GT(es.eigenvalues().minCoeff(), 1e-5);
    // c_m = Hdot_m qdot - 1/2 d(qdot^T H_m qdot)/dq.
    const auto mp = fw::compute_model(kArm, V3(q + h * qd), qd);
    const auto mm = fw::compute_model(kArm, V3(q - h * qd), qd);
    V3 c = (mp.hm - mm.hm) / (2 * h) * qd;
    for (int i = 0; i < 3; ++i) {
      V3 dq = V3::Zero();
      dq[i] = h;
      const auto a = fw::compute_model(kArm, V3(q + dq), qd);
      const auto b = fw::compute_model(kArm, V3(q - dq), qd);
      c[i] -= 0.5 * (qd.dot(a.hm * qd) - qd.dot(b.hm * qd)) / (2 * h);
    }
    EXPECT_NEAR((m.cm - c).norm(), 0.0, 1e-7 * (1.0 + c.norm()));
  }
}

TEST(Model, KernelVectorSpansKerJeAndGivesDetA) {
  for (const auto& [q, qd] : random_states(200, 4)) {
    const auto m = fw::compute_model(kArm, q, qd);
    EXPECT_NEAR((m.je * m.kernel).norm(), 0.0, 1e-15);
    Eigen::Matrix3d a;
    a.topRows<2>() = m.je;
    a.row(2) = m.h_bm;
    EXPECT_NEAR(m.det_a, a.determinant(), 1e-15);
    EXPECT_NEAR(m.h_bm.dot(m.kernel.transpose()), m.det_a, 1e-15);
  }
}

TEST(Model, EnergyConservedWithoutDampingAndStiffness) {
  fw::ArmParams<double> p = kArm;
  p.base_stiffness_N_m = 0;
  p.base_damping_Ns_m = 0;
  p.joint_damping_Nms_rad = {0, 0, 0};
  FullState s;
  s.q = V3(0.1, 0.5, -0.4);
  s.qd = V3(1.0, -1.5, 2.0);
  s.vb = 0.05;
  auto energy = [&](const FullState& x) { return fw::kinetic_energy_J(fw::compute_model(p, x.q, x.qd), x.vb, x.qd); };
  auto momentum = [&](const FullState& x) {
    const auto m = fw::compute_model(p, x.q, x.qd);
    return m.hb * x.vb + m.coupling_momentum_Ns;
  };
  const double e0 = energy(s);
  const double p0 = momentum(s);
  for (int k = 0; k < 20000; ++k) s = flexarm::test::rk4_step(p, s, V3::Zero(), 1e-4);
  EXPECT_NEAR(energy(s), e0, 1e-9 * e0);
  // With the spring also off, total x momentum H_b v_b + h_bm qdot is conserved.
  EXPECT_NEAR(momentum(s), p0, 1e-10);
}

TEST(Model, EnergyDecreasesWithDampingAndSpring) {
  FullState s;
  s.q = V3(0.1, 0.5, -0.4);
  s.qd = V3(1.0, -1.5, 2.0);
  s.xb = 1e-3;
  double prev = 1e300;
  for (int k = 0; k < 2000; ++k) {
    const auto m = fw::compute_model(kArm, s.q, s.qd);
    const double e = fw::kinetic_energy_J(m, s.vb, s.qd) + 0.5 * kArm.base_stiffness_N_m * s.xb * s.xb;
    EXPECT_LE(e, prev + 1e-15);
    prev = e;
    s = flexarm::test::rk4_step(kArm, s, V3::Zero(), 1e-4);
  }
}

TEST(Model, FloatAgreesWithDouble) {
  const fw::ArmParams<float> pf{};
  for (const auto& [q, qd] : random_states(100, 5)) {
    const auto md = fw::compute_model(kArm, q, qd);
    const auto mf = fw::compute_model(pf, fw::Vec3<float>(q.cast<float>()), fw::Vec3<float>(qd.cast<float>()));
    EXPECT_NEAR((mf.hm.cast<double>() - md.hm).norm(), 0.0, 1e-5 * md.hm.norm());
    EXPECT_NEAR((mf.cm.cast<double>() - md.cm).norm(), 0.0, 1e-5 * (1 + md.cm.norm()));
    EXPECT_NEAR(double(mf.det_a), md.det_a, 1e-8);
  }
}

namespace {
/// compute_model's H_m, c_m and h_bm in the matrix form the hand loops replaced (3x3
/// products over all columns of J_c): the loops must give the same bits.
template <class S>
void matrix_form(const fw::ArmParams<S>& p, const fw::Vec3<S>& q, const fw::Vec3<S>& qd, fw::Mat3<S>& hm,
                 fw::Vec3<S>& cm, fw::Row3<S>& h_bm) {
  const auto bodies = fw::link_bodies(p);
  std::array<fw::Vec2<S>, 4> joint;
  std::array<fw::Vec2<S>, 4> jvp;
  std::array<fw::Vec2<S>, 3> e;
  std::array<S, 3> om{};
  joint[0].setZero();
  jvp[0].setZero();
  S a = S(0);
  S w = S(0);
  for (int j = 0; j < 3; ++j) {
    a = a + q[j];
    w = w + qd[j];
    om[static_cast<std::size_t>(j)] = w;
    e[static_cast<std::size_t>(j)] = fw::detail::dir<S>(a);
  }
  for (std::size_t j = 0; j < 3; ++j) {
    joint[j + 1] = joint[j] + p.length_m[static_cast<int>(j)] * e[j];
    jvp[j + 1] = jvp[j] - ((p.length_m[static_cast<int>(j)] * om[j]) * om[j]) * e[j];
  }
  hm.setZero();
  cm.setZero();
  h_bm.setZero();
  for (std::size_t j = 0; j < 3; ++j) {
    const auto& b = bodies[j];
    const fw::Vec2<S> com = joint[j] + b.com_m * e[j];
    const fw::Vec2<S> com_vp = jvp[j] - ((b.com_m * om[j]) * om[j]) * e[j];
    fw::Mat23<S> jc = fw::Mat23<S>::Zero();
    for (std::size_t i = 0; i <= j; ++i) jc.col(static_cast<int>(i)) = fw::detail::perp<S>(com - joint[i]);
    fw::Row3<S> jw = fw::Row3<S>::Zero();
    for (std::size_t i = 0; i <= j; ++i) jw[static_cast<int>(i)] = S(1);
    const fw::Mat32<S> mjc_t = b.mass_kg * jc.transpose();
    const fw::Mat3<S> rot = (b.inertia_com_kgm2 * jw.transpose()) * jw;
    hm = hm + ((mjc_t * jc) + rot);
    cm = cm + mjc_t * com_vp;
    h_bm = h_bm + b.mass_kg * jc.row(0);
  }
}

template <class S> void expect_matrix_form_bits() {
  const fw::ArmParams<S> p{};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ang(-3.0, 3.0);
  std::uniform_real_distribution<double> spd(-3.0, 3.0);
  for (int n = 0; n < 500; ++n) {
    const fw::Vec3<S> q(S(ang(rng)), S(ang(rng)), S(ang(rng)));
    const fw::Vec3<S> qd(S(spd(rng)), S(spd(rng)), S(spd(rng)));
    fw::Mat3<S> hm;
    fw::Vec3<S> cm;
    fw::Row3<S> h_bm;
    matrix_form(p, q, qd, hm, cm, h_bm);
    const auto m = fw::compute_model(p, q, qd);
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k)
        EXPECT_EQ(std::bit_cast<std::uint64_t>(static_cast<double>(m.hm(i, k))),
                  std::bit_cast<std::uint64_t>(static_cast<double>(hm(i, k))));
      EXPECT_EQ(m.cm[i], cm[i]);
      EXPECT_EQ(m.h_bm[i], h_bm[i]);
    }
  }
}
}  // namespace

namespace {
/// fw::math::abs's generic form (compare and negate), the reference for the float and
/// double overloads (fabs: +0 for -0, a NaN with its sign cleared).
template <class S> S abs_branch(S x) { return x < S(0) ? -x : x; }
template <class S> void expect_abs_compares_as_the_branch() {
  constexpr S kInf = std::numeric_limits<S>::infinity();
  const S nan = std::numeric_limits<S>::quiet_NaN();
  std::vector<S> xs{S(0),
                    -S(0),
                    kInf,
                    -kInf,
                    nan,
                    -nan,
                    std::numeric_limits<S>::denorm_min(),
                    -std::numeric_limits<S>::denorm_min(),
                    std::numeric_limits<S>::max(),
                    std::numeric_limits<S>::lowest(),
                    S(1),
                    S(-1),
                    S(0.5),
                    S(-0.5)};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  for (int i = 0; i < 200; ++i) xs.push_back(S(u(rng)));
  for (const S x : xs) {
    const S a = fw::math::abs(x);
    const S b = abs_branch(x);
    EXPECT_TRUE((a == b) || (std::isnan(a) && std::isnan(b))) << x;
    EXPECT_FALSE(std::signbit(a)) << x;  // fabs, not the branch
    for (const S c : xs) {               // every form the firmware uses: c < |x|, c <= |x|, |x| > c, |x| < |c|
      EXPECT_EQ(c < a, c < b) << x << " " << c;
      EXPECT_EQ(c <= a, c <= b) << x << " " << c;
      EXPECT_EQ(a > c, b > c) << x << " " << c;
      EXPECT_EQ(a < fw::math::abs(c), b < abs_branch(c)) << x << " " << c;
    }
  }
}
}  // namespace

TEST(Model, MathAbsComparesAsTheBranchInFloatAndDouble) {
  expect_abs_compares_as_the_branch<float>();
  expect_abs_compares_as_the_branch<double>();
}

TEST(Model, HandLoopsGiveTheMatrixFormsBitsDouble) { expect_matrix_form_bits<double>(); }
TEST(Model, HandLoopsGiveTheMatrixFormsBitsFloat) { expect_matrix_form_bits<float>(); }

TEST(Model, ReciprocalDivisionIsTheDivisionInDoubleAndFloat) {
  const auto d = fw::make_reciprocal(0.74);
  const auto f = fw::make_reciprocal(0.74f);
  for (double a : {-3.7, -1e-9, 0.0, 0.123456789, 2.5}) {
    EXPECT_EQ(fw::divide<double>(a, d), a / 0.74);
    EXPECT_EQ(fw::divide<float>(static_cast<float>(a), f), static_cast<float>(a) / 0.74f);
  }
}

TEST(Model, FixedPointReciprocalDivisionWithinOneLsbOfTheQuotient) {
  namespace fx = flexarm::fx;
  using M = fw::Mass_kg<fw::FixedPoint>;
  using C = fw::Coupling_kgm<fw::FixedPoint>;
  using P = fw::Position_m<fw::FixedPoint>;
  using F = fw::Force_N<fw::FixedPoint>;
  using A = fw::BaseAccel_m_s2<fw::FixedPoint>;
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::int32_t> raw(-2147483647, 2147483647);
  std::uniform_real_distribution<double> mass(0.05, 7.9);
  int exact = 0;
  int total = 0;
  for (int n = 0; n < 200; ++n) {
    const M m = M::from_raw(fx::from_double<M>(mass(rng)).raw());
    const auto r = fw::make_reciprocal(m);
    ASSERT_NE(r.mantissa, 0);
    for (int i = 0; i < 200; ++i) {
      // Dividends whose quotient stays inside the result format (no saturation).
      const C c = C::from_raw(raw(rng) / 4);
      const F f = F::from_raw(raw(rng) / 256);
      fx::clear_status();
      const P p1 = fw::divide<P>(c, r);
      const P p0 = fx::quotient<P>(c, m);
      const A a1 = fw::divide<A>(f, r);
      const A a0 = fx::quotient<A>(f, m);
      if (fx::status().overflow) continue;  // the quotient itself saturated: checked below
      EXPECT_LE(std::llabs(static_cast<long long>(p1.raw()) - p0.raw()), 1);
      EXPECT_LE(std::llabs(static_cast<long long>(a1.raw()) - a0.raw()), 1);
      exact += (p1.raw() == p0.raw() ? 1 : 0) + (a1.raw() == a0.raw() ? 1 : 0);
      total += 2;
    }
  }
  EXPECT_GT(total, 10000);
  EXPECT_GT(exact, total * 9 / 10);  // mostly the same rounding as the quotient
}

TEST(Model, FixedPointReciprocalDivisionFlagsSaturationAndZero) {
  namespace fx = flexarm::fx;
  using M = fw::Mass_kg<fw::FixedPoint>;
  using P = fw::Position_m<fw::FixedPoint>;
  using C = fw::Coupling_kgm<fw::FixedPoint>;
  fx::clear_status();
  const P big = fw::divide<P>(C::from_raw(2147483647), fw::make_reciprocal(M::from_raw(3)));
  EXPECT_TRUE(fx::status().overflow);
  EXPECT_EQ(big.raw(), P::kRawMax);
  fx::clear_status();
  const auto zero = fw::make_reciprocal(M::from_raw(0));
  EXPECT_EQ(zero.mantissa, 0);
  const P z = fw::divide<P>(C::from_raw(1000), zero);
  EXPECT_TRUE(fx::status().div_by_zero);
  EXPECT_EQ(z.raw(), fx::quotient<P>(C::from_raw(1000), M::from_raw(0)).raw());
  fx::clear_status();
  EXPECT_EQ(fw::divide<P>(C::from_raw(-123456), fw::make_reciprocal(M::from_raw(-2 << 28))).raw(),
            fx::quotient<P>(C::from_raw(-123456), M::from_raw(-2 << 28)).raw());
  EXPECT_FALSE(fx::status().overflow);
}

TEST(Model, FixedPointReciprocalMantissaIsTheExactQuotient) {
  // make_reciprocal's 64/32 division (fx::detail::div_64_32) against the 64-bit
  // division it replaced, round(2^k / |d|): every bit length, the edges and a sample.
  namespace fx = flexarm::fx;
  using M = fw::Mass_kg<fw::FixedPoint>;
  std::vector<std::int32_t> raws{1, 2, 3, 5, 0x7FFF, 0x8000, 0x8001, 0x7FFFFFFF, -1, -3, -0x7FFFFFFF};
  for (int b = 1; b < 31; ++b) {
    raws.push_back(std::int32_t{1} << b);
    raws.push_back((std::int32_t{1} << b) + 1);
    raws.push_back((std::int32_t{1} << b) - 1);
  }
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::int32_t> raw(-2147483647, 2147483647);
  for (int i = 0; i < 20000; ++i) raws.push_back(raw(rng));
  for (const std::int32_t r : raws) {
    if (r == 0) continue;
    const auto rec = fw::make_reciprocal(M::from_raw(r));
    const std::uint64_t mag = static_cast<std::uint64_t>(r < 0 ? -static_cast<std::int64_t>(r) : r);
    const int k = 64 - std::countl_zero(mag) + 30;
    const std::uint64_t q = ((std::uint64_t{1} << k) + mag / 2U) / mag;
    ASSERT_EQ(rec.shift, k) << r;
    ASSERT_EQ(rec.mantissa, r < 0 ? -static_cast<std::int64_t>(q) : static_cast<std::int64_t>(q)) << r;
  }
  EXPECT_FALSE(fx::status().overflow);
}

TEST(Model, FixedPointLinkSumsSymmetricAndWithinTheirBound) {
  // Fixed point: H_m and c_m summed over the links in exact int64 and rounded once
  // (model.hpp, docs/fixed-point.md "Link sums"): H_m is symmetric bit for bit, and
  // against the double model at the same (fixed-point) state the error, which the
  // rounded inputs (angles, parameters, sincos) dominate, stays within the stated bound:
  // 4 LSB of Inertia for H_m, 2 LSB of Torque (Q1.30) for c_m, and 6 LSB of
  // Coupling for h_bm (still rounded per link). Measured over 20000 such
  // states: 3.50, 1.69 and 5.13 LSB (main, rounding H_m and c_m per link: 4.27, 1.82, 5.58).
  namespace fx = flexarm::fx;
  using FP = fw::FixedPoint;
  const fw::ArmParams<double> pd{};
  const fw::ArmParams<FP> pf = fw::convert_params<FP>(pd);
  std::mt19937 rng(5);
  // Inside the formats: |q1 + q2 + q3| < 4 rad (Angle Q2.29), link speeds up to 4.5 rad/s.
  std::uniform_real_distribution<double> ang(-1.3, 1.3);
  std::uniform_real_distribution<double> spd(-1.5, 1.5);
  double worst_hm = 0.0;
  double worst_cm = 0.0;
  double worst_hbm = 0.0;
  for (int n = 0; n < 2000; ++n) {
    fw::Vec3<fw::Angle_rad<FP>> qf;
    fw::Vec3<fw::Rate_rad_s<FP>> qdf;
    for (int i = 0; i < 3; ++i) {
      qf[i] = fx::from_double<fw::Angle_rad<FP>>(ang(rng));
      qdf[i] = fx::from_double<fw::Rate_rad_s<FP>>(spd(rng));
    }
    const V3 qd_d(fx::to_double(qdf[0]), fx::to_double(qdf[1]), fx::to_double(qdf[2]));
    const V3 q_d(fx::to_double(qf[0]), fx::to_double(qf[1]), fx::to_double(qf[2]));
    fx::clear_status();
    const auto mf = fw::compute_model(pf, qf, qdf);
    ASSERT_FALSE(fx::status().overflow);
    const auto md = fw::compute_model(pd, q_d, qd_d);
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(mf.hm(i, k).raw(), mf.hm(k, i).raw());
        worst_hm = std::max(worst_hm, std::abs(fx::to_double(mf.hm(i, k)) - md.hm(i, k)) / std::ldexp(1.0, -33));
      }
      worst_cm = std::max(worst_cm, std::abs(fx::to_double(mf.cm[i]) - md.cm[i]) / std::ldexp(1.0, -30));
      worst_hbm = std::max(worst_hbm, std::abs(fx::to_double(mf.h_bm[i]) - md.h_bm[i]) / std::ldexp(1.0, -32));
    }
  }
  EXPECT_LE(worst_hm, 4.0);
  EXPECT_LE(worst_cm, 2.0);
  EXPECT_LE(worst_hbm, 6.0);
  std::printf("link sums: max error H_m %.2f, c_m %.2f, h_bm %.2f LSB\n", worst_hm, worst_cm, worst_hbm);
}

namespace {
// The cycle starts the path at compute_model's tip_m (fw::control_init's tip_rel_m) instead
// of a second tip_position: the two must have the same bits in every scalar.
template <class S> void expect_model_tip_is_tip_position(const fw::ArmParams<S>& p) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ang(-1.3, 1.3);  // inside the fixed-point Angle format
  for (int n = 0; n < 2000; ++n) {
    fw::Vec3<fw::Angle_rad<S>> q;
    fw::Vec3<fw::Rate_rad_s<S>> qd;
    for (int i = 0; i < 3; ++i) {
      if constexpr (fw::kIsFixed<S>) {
        q[i] = flexarm::fx::from_double<fw::Angle_rad<S>>(ang(rng));
        qd[i] = flexarm::fx::from_double<fw::Rate_rad_s<S>>(ang(rng));
      } else {
        q[i] = S(ang(rng));
        qd[i] = S(ang(rng));
      }
    }
    const auto m = fw::compute_model(p, q, qd);
    const auto tip = fw::tip_position(p, q);
    for (int i = 0; i < 2; ++i) {
      if constexpr (fw::kIsFixed<S>) {
        ASSERT_EQ(m.tip_m[i].raw(), tip[i].raw()) << "state " << n;
      } else {
        ASSERT_EQ(std::bit_cast<std::uint64_t>(static_cast<double>(m.tip_m[i])),
                  std::bit_cast<std::uint64_t>(static_cast<double>(tip[i])))
            << "state " << n;
      }
    }
  }
}
}  // namespace

TEST(Model, ModelTipHasTheBitsOfTipPosition) {
  const fw::ArmParams<double> pd{};
  expect_model_tip_is_tip_position<double>(pd);
  expect_model_tip_is_tip_position<float>(fw::ArmParams<float>{});
  expect_model_tip_is_tip_position<fw::FixedPoint>(fw::convert_params<fw::FixedPoint>(pd));
}
