// Monte Carlo draws (flexarm/sim/montecarlo.hpp): the factors stay inside the issue's
// spreads, the plant gets them and the controller does not, the sensor stage quantises at
// the CAN LSBs, and a draw is a pure function of its seed.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "flexarm/hal/units.hpp"
#include "flexarm/sim/montecarlo.hpp"
#include "flexarm/sim/run.hpp"

namespace flexarm::sim {
namespace {

std::vector<double> all(const McFactors& f) {
  return {f.base_mass,      f.rod_mass[0], f.rod_mass[1], f.rod_mass[2], f.distal_mass[0], f.distal_mass[1],
          f.distal_mass[2], f.inertia[0],  f.inertia[1],  f.inertia[2],  f.base_stiffness, f.base_damping};
}

TEST(MonteCarlo, FactorsStayInsideTheSpreadsAndCoverThem) {
  double lo_m = 2.0;
  double hi_m = 0.0;
  double lo_k = 2.0;
  double hi_k = 0.0;
  std::set<std::uint64_t> seeds;
  for (std::size_t i = 0; i < 2000; ++i) {
    const std::uint64_t s = mc_draw_seed(42, i);
    seeds.insert(s);
    const std::vector<double> v = all(mc_factors(s));
    for (std::size_t j = 0; j < v.size(); ++j) {
      const bool stiff = j >= 10;
      (stiff ? lo_k : lo_m) = std::min(stiff ? lo_k : lo_m, v[j]);
      (stiff ? hi_k : hi_m) = std::max(stiff ? hi_k : hi_m, v[j]);
    }
  }
  EXPECT_EQ(seeds.size(), 2000U);
  EXPECT_GE(lo_m, 1.0 - kMcMassSpread);
  EXPECT_LE(hi_m, 1.0 + kMcMassSpread);
  EXPECT_GE(lo_k, 1.0 - kMcStiffnessSpread);
  EXPECT_LE(hi_k, 1.0 + kMcStiffnessSpread);
  // 2000 uniform draws reach within 1 % of the spread's ends.
  EXPECT_LT(lo_m, 1.0 - 0.99 * kMcMassSpread);
  EXPECT_GT(hi_k, 1.0 + 0.99 * kMcStiffnessSpread);
  // Same seed, same draw.
  EXPECT_EQ(all(mc_factors(mc_draw_seed(42, 7))), all(mc_factors(mc_draw_seed(42, 7))));
  EXPECT_NE(mc_draw_seed(42, 7), mc_draw_seed(43, 7));
}

TEST(MonteCarlo, ThePlantGetsTheFactorsTheControllerKeepsTableI) {
  SimConfig base = make_config(Profile::kRobust);
  const std::uint64_t seed = mc_draw_seed(1, 0);
  const SimConfig c = mc_config(base, seed, 1.0);
  const McFactors f = mc_factors(seed);
  ASSERT_TRUE(c.plant_arm.has_value());
  EXPECT_EQ(c.plant, PlantKind::kModel);
  EXPECT_EQ(c.arm.base_stiffness_N_m, base.arm.base_stiffness_N_m);
  EXPECT_EQ(c.plant_arm->base_stiffness_N_m, base.arm.base_stiffness_N_m * f.base_stiffness);
  EXPECT_EQ(c.plant_arm->distal_mass_kg[2], base.arm.distal_mass_kg[2] * f.distal_mass[2]);
  EXPECT_EQ(c.plant_arm->inertia_about_joint_kgm2[0], base.arm.inertia_about_joint_kgm2[0] * f.inertia[0]);
  EXPECT_TRUE(c.sensor.enabled);
  // The MuJoCo plant cannot take other parameters: a clear error, not a silent nominal plant.
  SimConfig m = c;
  m.plant = PlantKind::kMujoco;
  const RunResult r = run_scenario(m);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error.find("--plant model"), std::string::npos) << r.error;
}

// With the sensor stage on, the controller sees q on the encoder grid and x_b on the 1 nm
// grid (the recorded columns stay the plant's true state); off, nothing changes.
TEST(MonteCarlo, SensorNoiseChangesTheRunAndIsSeeded) {
  SimConfig c = make_config(Profile::kRobust);
  c.plant = PlantKind::kModel;
  c.scenario.duration_s = 0.5;
  c.scenario.path_length_m = 0.004;
  c.hold_s = 0.0;
  const RunResult clean = run_scenario(c);
  c.sensor.enabled = true;
  c.sensor.seed = 5;
  const RunResult a = run_scenario(c);
  const RunResult b = run_scenario(c);
  c.sensor.noise_lsb = 0.0;
  const RunResult q = run_scenario(c);
  ASSERT_TRUE(clean.ok() && a.ok() && b.ok() && q.ok());
  ASSERT_EQ(a.samples.size(), clean.samples.size());
  double diff = 0.0;
  double diff_q = 0.0;
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    EXPECT_EQ(a.samples[i].tau_Nm, b.samples[i].tau_Nm) << i;
    for (std::size_t j = 0; j < 3; ++j) {
      diff = std::max(diff, std::abs(a.samples[i].tau_Nm[j] - clean.samples[i].tau_Nm[j]));
      diff_q = std::max(diff_q, std::abs(q.samples[i].tau_Nm[j] - clean.samples[i].tau_Nm[j]));
    }
  }
  EXPECT_GT(diff, 0.0);
  EXPECT_GT(diff_q, 0.0);      // quantisation alone changes the torques too
  EXPECT_LT(diff, 0.3 * 0.1);  // but stays far below the torque limit
}

}  // namespace
}  // namespace flexarm::sim
