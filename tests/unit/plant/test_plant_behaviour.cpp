// The MuJoCo plant on its own: loading errors, conservation laws, held torque, determinism.
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "plant_fixture.hpp"

namespace flexarm::plant::test {
namespace {

const Joint3 kQ0{0.0, 20.0 * kDeg, 20.0 * kDeg};
const Joint3 kQd0{1.5, -2.0, 3.0};

std::string write_temp(const std::string& name, const std::string& text) {
  const auto path =
      std::filesystem::temp_directory_path() /
      ("flexarm_plant_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" + name);
  std::ofstream(path) << text;
  return path.string();
}

TEST(PlantLoad, DefaultModelLoads) {
  auto r = MujocoPlant::load();
  ASSERT_TRUE(r) << r.error;
  EXPECT_TRUE(r.error.empty());
  EXPECT_DOUBLE_EQ(r.plant->timestep_s(), 1e-4);
  EXPECT_EQ(r.plant->time_s(), 0.0);
  EXPECT_TRUE(r.plant->damping_enabled());
  EXPECT_TRUE(r.plant->stiffness_enabled());
}

TEST(PlantLoad, MissingFileIsAnErrorNotACrash) {
  auto r = MujocoPlant::load("/nonexistent/flexarm.xml");
  EXPECT_FALSE(r);
  EXPECT_NE(r.error.find("no such file"), std::string::npos) << r.error;
  EXPECT_FALSE(MujocoPlant::load(""));
}

TEST(PlantLoad, InvalidXmlIsAnErrorNotACrash) {
  const auto path = write_temp("broken.xml", "<mujoco><worldbody><body></mujoco>");
  auto r = MujocoPlant::load(path);
  EXPECT_FALSE(r);
  EXPECT_NE(r.error.find("could not load"), std::string::npos) << r.error;
  std::filesystem::remove(path);
}

TEST(PlantLoad, ValidMjcfOfAnotherRobotIsRejected) {
  const auto path = write_temp("pendulum.xml", R"(<mujoco><worldbody><body>
      <joint name="q1" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody></mujoco>)");
  auto r = MujocoPlant::load(path);
  EXPECT_FALSE(r);
  EXPECT_NE(r.error.find("not a flexarm model"), std::string::npos) << r.error;
  std::filesystem::remove(path);
}

TEST(PlantStep, RejectsBadPeriodAndTorqueWithoutStepping) {
  auto plant = load_default();
  ASSERT_TRUE(plant);
  plant->reset(kQ0);
  EXPECT_FALSE(plant->step({0.0, 0.0, 0.0}, 1.5e-4));
  EXPECT_FALSE(plant->step({0.0, 0.0, 0.0}, 0.0));
  EXPECT_FALSE(plant->step({0.0, 0.0, 0.0}, -1e-3));
  EXPECT_FALSE(plant->step({std::nan(""), 0.0, 0.0}));
  EXPECT_EQ(plant->time_s(), 0.0);
  EXPECT_TRUE(plant->step({0.0, 0.0, 0.0}));
  EXPECT_NEAR(plant->time_s(), 1e-3, 1e-15);
}

TEST(PlantStep, DivergenceIsReportedNotHidden) {
  // MuJoCo resets mjData on a huge or non-finite state; step must say so.
  auto plant = load_default();
  ASSERT_TRUE(plant);
  plant->reset(kQ0);
  const Status st = plant->step({1e20, 0.0, 0.0});
  EXPECT_FALSE(st);
  EXPECT_NE(st.message.find("non-finite"), std::string::npos) << st.message;
  plant->reset(kQ0);
  EXPECT_TRUE(plant->step({0.0, 0.0, 0.0}));
}

TEST(PlantStep, ResetSetsState) {
  auto plant = load_default();
  ASSERT_TRUE(plant);
  plant->reset(kQ0, 0.01, -0.2, kQd0);
  EXPECT_EQ(plant->base_x_m(), 0.01);
  EXPECT_EQ(plant->base_v_m_s(), -0.2);
  EXPECT_EQ(plant->q_rad(), kQ0);
  EXPECT_EQ(plant->qd_rad_s(), kQd0);
  EXPECT_EQ(plant->time_s(), 0.0);
}

// Runs `seconds` of zero-torque motion at 1 kHz from q0 with joint speeds kQd0 and base
// speed vb0, returning the largest relative drift of energy and momentum.
struct Drift {
  double energy = 0.0;
  double momentum = 0.0;
  double e0 = 0.0;
  double p0 = 0.0;
};
Drift run_free(MujocoPlant& plant, double seconds, double vb0) {
  plant.reset(kQ0, 0.0, vb0, kQd0);
  Drift d;
  d.e0 = plant.total_energy_J();
  d.p0 = plant.momentum_x_Ns();
  const int n = static_cast<int>(std::lround(seconds / 1e-3));
  for (int k = 0; k < n; ++k) {
    EXPECT_TRUE(plant.step({0.0, 0.0, 0.0}));
    d.energy = std::max(d.energy, std::abs(plant.total_energy_J() - d.e0) / d.e0);
    d.momentum = std::max(d.momentum, std::abs(plant.momentum_x_Ns() - d.p0));
  }
  return d;
}

TEST(PlantConservation, EnergyAndMomentumConservedWithoutSpringAndDamping) {
  auto plant = load_default();
  ASSERT_TRUE(plant);
  plant->set_damping_enabled(false);
  plant->set_stiffness_enabled(false);
  const Drift d = run_free(*plant, 2.0, 0.1);
  // momentum drift relative to the momentum scale sqrt(2 E H_b)
  const double p_scale = std::sqrt(2.0 * d.e0 * plant->mass_matrix(State{})(0, 0));
  std::printf(
      "[conservation] free: E0 %.6f J, max rel energy drift %.3e; p0 %.6f Ns, "
      "max momentum drift %.3e Ns (rel to scale %.3e)\n",
      d.e0, d.energy, d.p0, d.momentum, d.momentum / p_scale);
  EXPECT_LT(d.energy, 1e-6);
  EXPECT_LT(d.momentum / p_scale, 1e-6);
}

TEST(PlantConservation, EnergyConservedWithSpringWithoutDamping) {
  auto plant = load_default();
  ASSERT_TRUE(plant);
  plant->set_damping_enabled(false);
  const Drift d = run_free(*plant, 2.0, 0.1);
  std::printf("[conservation] spring on: max rel energy drift %.3e\n", d.energy);
  EXPECT_LT(d.energy, 1e-6);
  // The spring exchanges momentum with the ground: momentum must not be conserved.
  EXPECT_GT(d.momentum, 1e-3);
  // MuJoCo's own energy bookkeeping agrees with ours.
  EXPECT_NEAR(plant->mujoco_energy_J(), plant->total_energy_J(), 1e-12 * d.e0);
}

TEST(PlantConservation, EnergyDecreasesMonotonicallyWithDamping) {
  auto plant = load_default();
  ASSERT_TRUE(plant);
  plant->reset(kQ0, 0.005, 0.1, kQd0);
  double e_prev = plant->total_energy_J();
  const double e0 = e_prev;
  for (int k = 0; k < 2000; ++k) {
    ASSERT_TRUE(plant->step({0.0, 0.0, 0.0}));
    const double e = plant->total_energy_J();
    ASSERT_LE(e, e_prev + 1e-13 * e0) << "step " << k;
    e_prev = e;
  }
  EXPECT_LT(e_prev, 0.9 * e0);
  EXPECT_NEAR(plant->mujoco_energy_J(), plant->total_energy_J(), 1e-12 * e0);
}

TEST(PlantConservation, SwitchesRestoreTheModelValues) {
  auto plant = load_default();
  ASSERT_TRUE(plant);
  State s;
  s.base_x_m = 0.01;
  s.base_v_m_s = 0.1;
  s.qd_rad_s = kQd0;
  const Vec4 p_on = plant->passive(s);
  plant->set_damping_enabled(false);
  plant->set_stiffness_enabled(false);
  EXPECT_EQ(plant->passive(s), Vec4::Zero());
  EXPECT_EQ(plant->potential_energy_J(s), 0.0);
  plant->set_damping_enabled(true);
  plant->set_stiffness_enabled(true);
  EXPECT_EQ(plant->passive(s), p_on);
  EXPECT_DOUBLE_EQ(p_on[0], -191.0 * 0.01 - 0.33 * 0.1);
}

std::vector<State> run_torque_sequence(MujocoPlant& plant) {
  plant.reset(kQ0);
  std::vector<State> out;
  for (int k = 0; k < 500; ++k) {
    const double t = 1e-3 * k;
    const Joint3 tau{0.2 * std::sin(7.0 * t), -0.1 * std::cos(5.0 * t), 0.05};
    EXPECT_TRUE(plant.step(tau));
    out.push_back(plant.state());
  }
  return out;
}

// The 8 doubles' bits (std::bit_cast does not compile if State had padding).
using StateBits = std::array<std::uint64_t, 8>;
bool bit_identical(const State& a, const State& b) {
  return std::bit_cast<StateBits>(a) == std::bit_cast<StateBits>(b);
}

TEST(PlantStep, TorqueRunsAreBitIdentical) {
  auto a = load_default();
  auto b = load_default();
  ASSERT_TRUE(a && b);
  const auto ra = run_torque_sequence(*a);
  const auto rb = run_torque_sequence(*b);
  ASSERT_EQ(ra.size(), rb.size());
  for (std::size_t k = 0; k < ra.size(); ++k) ASSERT_TRUE(bit_identical(ra[k], rb[k])) << k;
  // Same plant again after reset: still identical (reset clears everything).
  const auto rc = run_torque_sequence(*a);
  for (std::size_t k = 0; k < ra.size(); ++k) ASSERT_TRUE(bit_identical(ra[k], rc[k])) << k;
  // And the torque did something.
  a->reset(kQ0);
  for (int k = 0; k < 500; ++k) ASSERT_TRUE(a->step({0.0, 0.0, 0.0}));
  EXPECT_FALSE(bit_identical(a->state(), ra.back()));
  EXPECT_GT(std::abs(a->q_rad()[0] - ra.back().q_rad[0]), 1e-3);
}

TEST(PlantStep, TorqueHeldOverThePeriodEqualsTenSubsteps) {
  auto a = load_default();
  auto b = load_default();
  ASSERT_TRUE(a && b);
  a->reset(kQ0, 0.0, 0.0, kQd0);
  b->reset(kQ0, 0.0, 0.0, kQd0);
  const Joint3 tau{0.3, -0.2, 0.1};
  ASSERT_TRUE(a->step(tau, 1e-3));
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(b->step(tau, 1e-4));
  EXPECT_TRUE(bit_identical(a->state(), b->state()));
  EXPECT_EQ(a->time_s(), b->time_s());
  EXPECT_EQ(a->base_a_m_s2(), b->base_a_m_s2());
}

TEST(PlantStep, AccelerationIsTheDynamicsAtTheFinalStateUnderTheHeldTorque) {
  auto plant = load_default();
  ASSERT_TRUE(plant);
  plant->reset(kQ0, 0.002, 0.05, kQd0);
  const Joint3 tau{0.3, -0.2, 0.1};
  ASSERT_TRUE(plant->step(tau));
  const State s = plant->state();
  const Vec4 f = Vec4(0.0, tau[0], tau[1], tau[2]) + plant->passive(s) - plant->bias(s);
  const Vec4 acc = plant->mass_matrix(s).ldlt().solve(f);
  const auto qdd = plant->qdd_rad_s2();
  EXPECT_NEAR(plant->base_a_m_s2(), acc[0], 1e-12 * acc.norm());
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(qdd[static_cast<std::size_t>(i)], acc[i + 1], 1e-12 * acc.norm());
  // Starting from rest at q0, a constant torque for 1 ms: displacement ~ 1/2 a t^2.
  plant->reset(kQ0);
  const Vec4 a0 = plant->mass_matrix(plant->state()).ldlt().solve(Vec4(0.0, tau[0], tau[1], tau[2]));
  ASSERT_TRUE(plant->step(tau));
  EXPECT_NEAR(plant->base_x_m(), 0.5 * a0[0] * 1e-6, 0.02 * std::abs(0.5 * a0[0] * 1e-6));
  EXPECT_NEAR(plant->q_rad()[0], 0.5 * a0[1] * 1e-6, 0.02 * std::abs(0.5 * a0[1] * 1e-6));
}

}  // namespace
}  // namespace flexarm::plant::test
