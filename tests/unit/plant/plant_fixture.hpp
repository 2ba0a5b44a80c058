// Shared helpers for the plant tests.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "flexarm/fw/model.hpp"
#include "flexarm/fw/params.hpp"
#include "flexarm/plant/mujoco_plant.hpp"

namespace flexarm::plant::test {

inline constexpr double kDeg = 3.14159265358979323846 / 180.0;

inline std::unique_ptr<MujocoPlant> load_default() {
  auto r = MujocoPlant::load();
  EXPECT_TRUE(r) << r.error;
  return std::move(r.plant);
}

inline fw::Vec3<double> to_vec(const Joint3& a) { return {a[0], a[1], a[2]}; }

/// Random state: angles anywhere, joint speeds up to 5 rad/s, base within 5 cm, 1 m/s.
inline State random_state(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> ang(-3.14159265358979323846, 3.14159265358979323846);
  std::uniform_real_distribution<double> w(-5.0, 5.0);
  std::uniform_real_distribution<double> x(-0.05, 0.05);
  std::uniform_real_distribution<double> v(-1.0, 1.0);
  State s;
  s.base_x_m = x(rng);
  s.base_v_m_s = v(rng);
  for (auto& q : s.q_rad) q = ang(rng);
  for (auto& qd : s.qd_rad_s) qd = w(rng);
  return s;
}

}  // namespace flexarm::plant::test
