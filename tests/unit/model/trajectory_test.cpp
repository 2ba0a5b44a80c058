// Time scaling and reparameterisation (Sec. IV.C).
#include <gtest/gtest.h>

#include "flexarm/fw/trajectory.hpp"

namespace fw = flexarm::fw;

TEST(Trajectory, QuinticBoundaryConditions) {
  const auto q = fw::quintic_to_rest<double>(2.0, 1.5, 0.3, 0.4, -0.2, 1.0);
  const auto a = fw::evaluate(q, 2.0);
  EXPECT_NEAR(a.s, 0.3, 1e-14);
  EXPECT_NEAR(a.sd_1_s, 0.4, 1e-14);
  EXPECT_NEAR(a.sdd_1_s2, -0.2, 1e-13);
  const auto b = fw::evaluate(q, 3.5);
  EXPECT_NEAR(b.s, 1.0, 1e-13);
  EXPECT_NEAR(b.sd_1_s, 0.0, 1e-13);
  EXPECT_NEAR(b.sdd_1_s2, 0.0, 1e-12);
  // Held outside the interval.
  EXPECT_NEAR(fw::evaluate(q, 10.0).s, 1.0, 1e-13);
  EXPECT_EQ(fw::evaluate(q, 10.0).sd_1_s, 0.0);
  // Rest-to-rest: peak speed 15/8 of the mean at mid time.
  const auto r = fw::quintic_to_rest<double>(0.0, 2.0, 0.0, 0.0, 0.0, 1.0);
  EXPECT_NEAR(fw::evaluate(r, 1.0).sd_1_s, 1.875 / 2.0, 1e-13);
  EXPECT_NEAR(fw::evaluate(r, 1.0).s, 0.5, 1e-13);
}

TEST(Trajectory, DerivativesAreConsistent) {
  const auto q = fw::quintic_to_rest<double>(0.0, 3.5, 0.0, 0.0, 0.0, 1.0);
  const double h = 1e-6;
  for (double t = 0.1; t < 3.4; t += 0.1) {
    const auto p = fw::evaluate(q, t);
    EXPECT_NEAR(p.sd_1_s, (fw::evaluate(q, t + h).s - fw::evaluate(q, t - h).s) / (2 * h), 1e-7);
    EXPECT_NEAR(p.sdd_1_s2, (fw::evaluate(q, t + h).sd_1_s - fw::evaluate(q, t - h).sd_1_s) / (2 * h), 1e-6);
  }
}

TEST(Trajectory, ReparameterisationInvertsThePath) {
  fw::LinePath<double> path;
  path.start_m = {0.27, 0.098};
  path.length_m = 0.028;
  const fw::PathPoint<double> p{0.4, 0.7, -0.3};
  const auto t = fw::tip_target(path, p);
  EXPECT_NEAR(t.x_m.x(), 0.27 - 0.4 * 0.028, 1e-15);  // heading in -x
  const auto back = fw::project_onto_path(path, t.x_m, t.v_m_s, t.a_m_s2);
  EXPECT_NEAR(back.s, p.s, 1e-12);
  EXPECT_NEAR(back.sd_1_s, p.sd_1_s, 1e-12);
  EXPECT_NEAR(back.sdd_1_s2, p.sdd_1_s2, 1e-12);
}

TEST(Trajectory, SpeedRampIsSmooth) {
  const fw::SpeedRamp<double> r{1.0, 0.5, 0.0, -2e-3};
  double v = 0;
  double a = 0;
  fw::evaluate(r, 0.9, v, a);
  EXPECT_EQ(v, 0.0);
  EXPECT_EQ(a, 0.0);
  fw::evaluate(r, 1.25, v, a);
  EXPECT_NEAR(v, -1e-3, 1e-15);
  fw::evaluate(r, 1.5, v, a);
  EXPECT_NEAR(v, -2e-3, 1e-15);
  EXPECT_NEAR(a, 0.0, 1e-15);
}
