// Model checks: Jacobians against finite differences, H_m symmetric positive definite,
// energy and momentum identities, the kernel vector and det A (paper eqs. (1)-(6), (13)).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>
#include <utility>

#include "flexarm/fw/model.hpp"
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
  for (const auto& [q, qd] : {std::pair{V3(0.3, -0.8, 1.2), V3(0.5, -1.0, 2.0)},
                              std::pair{V3(0.0, 0.35, 0.35), V3(0.0, 0.0, 0.0)}}) {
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
  auto energy = [&](const FullState& x) {
    return fw::kinetic_energy_J(fw::compute_model(p, x.q, x.qd), x.vb, x.qd);
  };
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
