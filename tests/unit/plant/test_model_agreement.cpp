// The controller's hand-derived model (firmware/include/flexarm/fw/model.hpp) against
// MuJoCo's dynamics of plant_sim/model/flexarm.xml at many random states.
#include <Eigen/Dense>
#include <algorithm>
#include <cstdio>

#include "plant_fixture.hpp"

namespace flexarm::plant::test {
namespace {

constexpr int kStates = 1000;
constexpr double kRelTol = 1e-9;

struct Worst {
  double rel = 0.0;
  int state = -1;
  int row = -1;
  int col = -1;
  void update(double r, int s, int i, int j) {
    if (r > rel) *this = {r, s, i, j};
  }
};

TEST(PlantModelAgreement, MassMatrixAndBiasMatchFirmwareAtRandomStates) {
  auto plant = load_default();
  ASSERT_TRUE(plant);
  const fw::ArmParams<double> p{};
  std::mt19937_64 rng(20240601);
  Worst wm;
  Worst wc;
  Worst whbm;
  Worst whdot;
  Worst wsym;
  for (int n = 0; n < kStates; ++n) {
    const State s = random_state(rng);
    const auto terms = fw::compute_model(p, to_vec(s.q_rad), to_vec(s.qd_rad_s));
    const Mat4 m_fw = fw::full_mass_matrix(terms);
    const Vec4 c_fw = fw::full_bias(terms);
    const Mat4 m_mj = plant->mass_matrix(s);
    const Vec4 c_mj = plant->bias(s);

    const double m_scale = m_mj.norm();
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) wm.update(std::abs(m_fw(i, j) - m_mj(i, j)) / m_scale, n, i, j);
    }
    wsym.update((m_mj - m_mj.transpose()).cwiseAbs().maxCoeff() / m_scale, n, -1, -1);
    // Coupling row h_bm = M(0, 1..3), relative to its own norm.
    const double hbm_scale = m_mj.block<1, 3>(0, 1).norm();
    for (int j = 1; j < 4; ++j) {
      whbm.update(std::abs(m_fw(0, j) - m_mj(0, j)) / hbm_scale, n, 0, j);
    }
    // Bias relative to its own norm (guarded by the natural scale ||M|| |v|^2, since the
    // velocity-product vector of a random state can be small).
    const Vec4 v(s.base_v_m_s, s.qd_rad_s[0], s.qd_rad_s[1], s.qd_rad_s[2]);
    const double c_scale = std::max(c_mj.norm(), 1e-3 * m_scale * v.squaredNorm());
    for (int i = 0; i < 4; ++i) wc.update(std::abs(c_fw[i] - c_mj[i]) / c_scale, n, i, -1);
    whdot.update(std::abs(terms.h_bm_dot_qd - c_mj[0]) / c_scale, n, 0, -1);
  }
  std::printf(
      "[agreement] %d states: max rel err  M %.3e (state %d, entry %d,%d)  "
      "h_bm %.3e  bias %.3e (state %d, entry %d)  hdot_bm qdot %.3e  "
      "MuJoCo M asymmetry %.3e\n",
      kStates, wm.rel, wm.state, wm.row, wm.col, whbm.rel, wc.rel, wc.state, wc.row, whdot.rel, wsym.rel);
  RecordProperty("max_rel_err_mass_matrix", std::to_string(wm.rel));
  RecordProperty("max_rel_err_bias", std::to_string(wc.rel));
  EXPECT_LT(wm.rel, kRelTol) << "worst entry (" << wm.row << "," << wm.col << ") at state " << wm.state;
  EXPECT_LT(whbm.rel, kRelTol);
  EXPECT_LT(wc.rel, kRelTol) << "worst entry " << wc.row << " at state " << wc.state;
  EXPECT_LT(whdot.rel, kRelTol);
  EXPECT_LT(wsym.rel, 1e-15);
}

TEST(PlantModelAgreement, BaseTermsDoNotDependOnBaseState) {
  // M is independent of x_b and the bias of v_b (h_bm is a gradient, so the v_b qdot
  // terms cancel in the arm rows); the firmware model assumes both.
  auto plant = load_default();
  ASSERT_TRUE(plant);
  std::mt19937_64 rng(7);
  for (int n = 0; n < 100; ++n) {
    State a = random_state(rng);
    State b = a;
    b.base_x_m = -a.base_x_m + 0.01;
    b.base_v_m_s = -3.0 * a.base_v_m_s + 0.5;
    const Mat4 da = plant->mass_matrix(a) - plant->mass_matrix(b);
    const Vec4 dc = plant->bias(a) - plant->bias(b);
    EXPECT_LT(da.cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT(dc.cwiseAbs().maxCoeff(), 1e-12 * plant->bias(a).norm() + 1e-15);
  }
}

TEST(PlantModelAgreement, BaseMassAndArmMass) {
  auto plant = load_default();
  ASSERT_TRUE(plant);
  const fw::ArmParams<double> p{};
  const Mat4 m = plant->mass_matrix(State{});
  EXPECT_NEAR(m(0, 0), 1.14, 1e-14);  // m_b + m_tot, paper notes
  EXPECT_NEAR(m(0, 0), fw::base_inertia_kg(p), 1e-14);
  EXPECT_NEAR(fw::arm_mass_kg(p), 0.74, 1e-14);
}

TEST(PlantModelAgreement, KinematicsAndJacobianMatchFirmware) {
  auto plant = load_default();
  ASSERT_TRUE(plant);
  const fw::ArmParams<double> p{};
  std::mt19937_64 rng(99);
  double worst_tip = 0.0;
  double worst_je = 0.0;
  for (int n = 0; n < 500; ++n) {
    const State s = random_state(rng);
    const auto terms = fw::compute_model(p, to_vec(s.q_rad), to_vec(s.qd_rad_s));
    const auto tip = plant->tip_position_m(s);
    worst_tip = std::max({worst_tip, std::abs(tip[0] - terms.tip_m.x()), std::abs(tip[1] - terms.tip_m.y())});
    worst_je = std::max(worst_je, (plant->tip_jacobian(s) - terms.je).cwiseAbs().maxCoeff());
  }
  std::printf("[agreement] tip max abs err %.3e m, J_e max abs err %.3e m\n", worst_tip, worst_je);
  EXPECT_LT(worst_tip, 1e-15);
  EXPECT_LT(worst_je, 1e-15);
}

TEST(PlantModelAgreement, InitialConfigurationTipAndDetA) {
  auto plant = load_default();
  ASSERT_TRUE(plant);
  const fw::ArmParams<double> p{};
  const Joint3 q0{0.0, 20.0 * kDeg, 20.0 * kDeg};
  plant->reset(q0);
  const auto tip = plant->tip_position_m();
  EXPECT_NEAR(tip[0], 0.27057, 5e-6);  // paper notes: (0.27057, 0.09848) m
  EXPECT_NEAR(tip[1], 0.09848, 5e-6);
  const fw::Vec2<double> fw_tip = fw::tip_position(p, to_vec(q0));
  EXPECT_NEAR(tip[0], fw_tip.x(), 1e-15);
  EXPECT_NEAR(tip[1], fw_tip.y(), 1e-15);
  // det A = det [J_e; h_bm] from MuJoCo's quantities only: 6.815e-5 kg m^3 in magnitude.
  State s;
  s.q_rad = q0;
  Eigen::Matrix3d a;
  a.topRows<2>() = plant->tip_jacobian(s);
  a.row(2) = plant->mass_matrix(s).block<1, 3>(0, 1);
  EXPECT_NEAR(std::abs(a.determinant()), 6.815e-5, 5e-9);
  const auto terms = fw::compute_model(p, to_vec(q0), fw::Vec3<double>(fw::Vec3<double>::Zero()));
  EXPECT_NEAR(a.determinant(), terms.det_a, 1e-15);
}

TEST(PlantModelAgreement, ForwardDynamicsWithPassiveForcesMatchFirmware) {
  // qacc of the plant (zero torque) against M_fw^-1 (passive - bias_fw), with the passive
  // forces written from ArmParams: -k_b x_b - d_b v_b on the base, -D_m qdot on the joints.
  auto plant = load_default();
  ASSERT_TRUE(plant);
  const fw::ArmParams<double> p{};
  std::mt19937_64 rng(3);
  double worst = 0.0;
  for (int n = 0; n < 500; ++n) {
    const State s = random_state(rng);
    const auto terms = fw::compute_model(p, to_vec(s.q_rad), to_vec(s.qd_rad_s));
    Vec4 passive;
    passive[0] = -p.base_stiffness_N_m * s.base_x_m - p.base_damping_Ns_m * s.base_v_m_s;
    for (int i = 0; i < 3; ++i) {
      passive[i + 1] = -p.joint_damping_Nms_rad[static_cast<std::size_t>(i)] * s.qd_rad_s[static_cast<std::size_t>(i)];
    }
    const Vec4 passive_mj = plant->passive(s);
    EXPECT_LT((passive - passive_mj).cwiseAbs().maxCoeff(), 1e-14 * (1.0 + passive.norm()));
    const Vec4 acc_fw = fw::full_mass_matrix(terms).ldlt().solve(passive - fw::full_bias(terms));
    plant->reset(s.q_rad, s.base_x_m, s.base_v_m_s, s.qd_rad_s);
    const auto qdd = plant->qdd_rad_s2();
    const Vec4 acc_mj(plant->base_a_m_s2(), qdd[0], qdd[1], qdd[2]);
    worst = std::max(worst, (acc_fw - acc_mj).norm() / acc_mj.norm());
  }
  std::printf("[agreement] forward dynamics max rel err %.3e\n", worst);
  EXPECT_LT(worst, 1e-9);
}

}  // namespace
}  // namespace flexarm::plant::test
