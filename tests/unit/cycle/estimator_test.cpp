// Base-state observer accuracy against truth: (1) the base ODE driven by a known force,
// integrated finely, gauge quantised to 1 nm; (2) closed loop through the cycle on the
// fake bus with the MuJoCo (or model) plant: the neighbourhood entry fires at the time
// of the true-state run (flexarm-sim, --transport delayed-quantised); (3) the float controller: its
// estimator designed in double and converted, and fig7 through fw::Cycle<float> within a
// few per cent of fw::Cycle<double>.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "flexarm/fw/estimator.hpp"
#include "flexarm/fw/params_convert.hpp"
#include "flexarm/sim/config.hpp"
#include "flexarm/sim/plant.hpp"
#include "flexarm/sim/run.hpp"
#include "rig.hpp"

using namespace flexarm;
using namespace flexarm::test;

TEST(Estimator, KalmanGainConvergesAndIsStable) {
  fw::BaseEstimator<double> e;
  ASSERT_TRUE(e.init(fw::ArmParams<double>{}, fw::EstimatorParams<double>{}));
  const auto l = e.gain();
  EXPECT_GT(l(0), 0.0);
  EXPECT_LT(l(0), 1.0);
  EXPECT_GT(l(1), 0.0);
  // Error dynamics (I - L C) Phi: both eigenvalues inside the unit circle.
  fw::Mat2<double> ikc = fw::Mat2<double>::Identity();
  ikc(0, 0) -= l(0);
  ikc(1, 0) -= l(1);
  const fw::Mat2<double> f = ikc * e.phi();
  const double tr = f.trace();
  const double det = f.determinant();
  const double disc = tr * tr / 4 - det;
  const double rho = disc >= 0 ? std::abs(tr / 2) + std::sqrt(disc) : std::sqrt(det);
  EXPECT_LT(rho, 1.0);
  std::printf("gain l_x=%.6g l_v=%.6g 1/s, spectral radius %.6f\n", l(0), l(1), rho);
}

TEST(Estimator, KnownForceQuantisedGauge) {
  const fw::ArmParams<double> arm{};
  const double hb = fw::base_inertia_kg(arm);
  const double kb = arm.base_stiffness_N_m;
  const double db = arm.base_damping_Ns_m;
  auto force = [](double t) {
    return 0.08 * std::sin(9.0 * t) + 0.05 * std::sin(31.0 * t + 0.3) + (t > 1.0 ? 0.02 : 0.0);
  };
  fw::BaseEstimator<double> e;
  ASSERT_TRUE(e.init(arm, fw::EstimatorParams<double>{}));
  double x = 0;
  double v = 0;
  const double dt = 1e-3;
  const int sub = 100;
  double max_ev = 0;
  double max_ea = 0;
  double max_ex = 0;
  double max_v = 0;
  double max_a = 0;
  for (int k = 0; k < 4000; ++k) {
    const double t = k * dt;
    // Piecewise-linear force between samples (what the cycle assumes: the mean over the
    // interval is the average of its end values); the step at t = 1 s is a surprise.
    const double w_now = force(t);
    const double w_prev = force(t - dt);
    const double y = std::round(x * 1e9) * 1e-9;  // 1 nm gauge
    const auto est = e.update(true, y, 0.5 * (w_prev + w_now), w_now);
    const double a_true = (-kb * x - db * v - w_now) / hb;
    if (t > 0.2 && std::abs(t - 1.0) > 0.05) {
      max_ex = std::max(max_ex, std::abs(est.deflection_m - x));
      max_ev = std::max(max_ev, std::abs(est.velocity_m_s - v));
      max_ea = std::max(max_ea, std::abs(est.accel_m_s2 - a_true));
    }
    max_v = std::max(max_v, std::abs(v));
    max_a = std::max(max_a, std::abs(a_true));
    // Truth: RK4 on the base ODE with the force interpolated linearly in the interval.
    for (int s = 0; s < sub; ++s) {
      const double h = dt / sub;
      const double ts = t + s * h;
      auto w = [&](double tt) { return force(t) + (force(t + dt) - force(t)) * (tt - t) / dt; };
      auto acc = [&](double xx, double vv, double tt) { return (-kb * xx - db * vv - w(tt)) / hb; };
      const double k1x = v;
      const double k1v = acc(x, v, ts);
      const double k2x = v + 0.5 * h * k1v;
      const double k2v = acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v, ts + 0.5 * h);
      const double k3x = v + 0.5 * h * k2v;
      const double k3v = acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v, ts + 0.5 * h);
      const double k4x = v + h * k3v;
      const double k4v = acc(x + h * k3x, v + h * k3v, ts + h);
      x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
      v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  }
  std::printf("peak |v| %.3g m/s |a| %.3g m/s^2; max error x %.3g m, v %.3g m/s, a %.3g m/s^2\n", max_v, max_a, max_ex,
              max_ev, max_ea);
  EXPECT_LT(max_ex, 2e-9);
  EXPECT_LT(max_ev, 2e-6);  // ~0.1 % of the peak base speed
  EXPECT_LT(max_ea, 1e-4);  // 1 % of the robust entry threshold (0.01 m/s^2)
}

TEST(Estimator, ClosedLoopEntryTimeMatchesTrueStateRun) {
  sim::SimConfig cfg = sim::make_config(sim::Profile::kRobust);
  sim::apply_toml_file(cfg, sim::resolve_scenario_path("fig7-com"));
  cfg.transport.kind = sim::TransportKind::kDelayedQuantised;
  cfg.record_timeseries = false;
  const sim::RunResult ref = sim::run_scenario(cfg);
  ASSERT_TRUE(ref.ok()) << ref.error;
  ASSERT_TRUE(ref.summary.t_in_s.has_value());
  const double t_in_ref = *ref.summary.t_in_s;

  std::string err;
  std::unique_ptr<sim::Plant> plant = sim::make_plant(cfg, err);
  ASSERT_TRUE(plant) << err;
  sim::Joint3 q0{};
  for (std::size_t i = 0; i < 3; ++i) q0[i] = cfg.scenario.q0_rad[static_cast<int>(i)];
  plant->reset(q0, 0.0, 0.0);
  fw::CycleConfig<double> c{};
  c.arm = cfg.arm;
  c.control = cfg.control;
  c.scenario = cfg.scenario;
  Rig r(c);
  auto sync_plant = [&]() {
    const sim::PlantState ps = plant->state();
    r.bus.q = ps.q_rad;
    r.bus.qd = ps.qd_rad_s;
    r.bus.deflection_m = ps.base_x_m;
  };
  sync_plant();
  ASSERT_TRUE(r.bring_up());
  // bring_up's last step ran the first control cycle; step the plant under what the
  // drives latched at that SYNC, then keep going.
  double t_in = -1;
  double max_ea = 0;
  double max_ev = 0;
  double peak_a = 0;
  for (int k = 0; k < 6000 && t_in < 0; ++k) {
    ASSERT_TRUE(plant->step(r.bus.applied_torque_Nm(), 1e-3).empty());
    sync_plant();
    const auto& rep = r.step();
    ASSERT_FALSE(r.cycle.faulted()) << fw::fault_cause_message(r.cycle.fault().cause);
    const sim::PlantState ps = plant->state();
    if (rep.t_s > 0.05) {
      max_ev = std::max(max_ev, std::abs(rep.meas.base_velocity_m_s - ps.base_v_m_s));
      max_ea = std::max(max_ea, std::abs(rep.meas.base_accel_m_s2 - ps.base_a_m_s2));
      peak_a = std::max(peak_a, std::abs(ps.base_a_m_s2));
    }
    if (rep.out.mode == fw::Mode::kNeighbourhood) t_in = rep.t_s;
  }
  std::printf("t_in %.4f s (true-state run %.4f s); max |v err| %.3g m/s, |a err| %.3g m/s^2 (peak %.3g)\n", t_in,
              t_in_ref, max_ev, max_ea, peak_a);
  ASSERT_GT(t_in, 0.0);
  EXPECT_NEAR(t_in, t_in_ref, 0.010);
}

TEST(Estimator, FloatIsDesignedInDoubleAndConverted) {
  // The Riccati iteration's convergence test (1e-13) is below float's resolution: the
  // design runs in double for every scalar and is converted (design_observer).
  fw::BaseEstimator<double> d;
  fw::BaseEstimator<float> f;
  ASSERT_TRUE(d.init(fw::ArmParams<double>{}, fw::EstimatorParams<double>{}));
  ASSERT_TRUE(f.init(fw::ArmParams<float>{}, fw::EstimatorParams<float>{}));
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(static_cast<double>(f.gain()(i)), d.gain()(i), 1e-5 * std::abs(d.gain()(i))) << i;
    EXPECT_NEAR(static_cast<double>(f.gamma()(i)), d.gamma()(i), 1e-5 * std::abs(d.gamma()(i)) + 1e-12) << i;
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(static_cast<double>(f.phi()(i, j)), d.phi()(i, j), 1e-5 * std::abs(d.phi()(i, j)) + 1e-9);
    }
  }
  // Double: the design's values unchanged (init from the design = init from the params).
  const fw::ScalarEstimatorDesign des =
      fw::design_estimator_scalar(fw::ArmParams<double>{}, fw::EstimatorParams<double>{});
  ASSERT_TRUE(des.ok);
  EXPECT_EQ(fw::Vec2<double>(des.gain[0], des.gain[1]), d.gain());
  EXPECT_EQ(des.phi[0][1], d.phi()(0, 1));
  EXPECT_EQ(des.phi[1][0], d.phi()(1, 0));
  // Unusable parameters are still refused.
  fw::EstimatorParams<float> bad{};
  bad.period_s = 0.0F;
  EXPECT_FALSE(fw::BaseEstimator<float>{}.init(fw::ArmParams<float>{}, bad));
}

namespace {
struct ClosedLoop {
  bool faulted = false;
  std::string fault;
  double t_in_s = -1.0;
  double peak_base_x_m = 0.0;  ///< plant truth
  int run_cycles = 0;
};

/// fig7 through fw::Cycle<S> on the fake bus against the plant, motion + hold_s.
template <class S> ClosedLoop closed_loop_fig7(double hold_s) {
  ClosedLoop res;
  sim::SimConfig cfg = sim::make_config(sim::Profile::kRobust);
  sim::apply_toml_file(cfg, sim::resolve_scenario_path("fig7-com"));
  std::string err;
  std::unique_ptr<sim::Plant> plant = sim::make_plant(cfg, err);
  if (!plant) {
    res.faulted = true;
    res.fault = err;
    return res;
  }
  sim::Joint3 q0{};
  for (std::size_t i = 0; i < 3; ++i) q0[i] = cfg.scenario.q0_rad[static_cast<int>(i)];
  plant->reset(q0, 0.0, 0.0);
  fw::CycleConfig<S> c{};
  c.arm = fw::convert_params<S>(cfg.arm);
  c.control = fw::convert_params<S>(cfg.control);
  c.scenario = fw::convert_params<S>(cfg.scenario);
  RigT<S> r(c);
  auto sync_plant = [&]() {
    const sim::PlantState ps = plant->state();
    r.bus.q = ps.q_rad;
    r.bus.qd = ps.qd_rad_s;
    r.bus.deflection_m = ps.base_x_m;
  };
  sync_plant();
  if (!r.bring_up()) {
    res.faulted = true;
    res.fault = "bring-up failed";
    return res;
  }
  const int n = static_cast<int>((cfg.scenario.duration_s + hold_s) * 1000.0);
  for (int k = 0; k < n; ++k) {
    const std::string perr = plant->step(r.bus.applied_torque_Nm(), 1e-3);
    if (!perr.empty()) {
      res.faulted = true;
      res.fault = perr;
      return res;
    }
    sync_plant();
    const auto& rep = r.step();
    if (r.cycle.faulted()) {
      res.faulted = true;
      res.fault = fw::fault_cause_message(r.cycle.fault().cause);
      return res;
    }
    res.peak_base_x_m = std::max(res.peak_base_x_m, std::abs(plant->state().base_x_m));
    if (rep.out.mode == fw::Mode::kNeighbourhood && res.t_in_s < 0.0) res.t_in_s = static_cast<double>(rep.t_s);
  }
  res.run_cycles = static_cast<int>(r.cycle.run_cycles());
  return res;
}
}  // namespace

TEST(Estimator, FloatCycleRunsFig7LikeDouble) {
  const ClosedLoop d = closed_loop_fig7<double>(0.5);
  const ClosedLoop f = closed_loop_fig7<float>(0.5);
  ASSERT_FALSE(d.faulted) << d.fault;
  ASSERT_FALSE(f.faulted) << f.fault;
  std::printf("fig7 through the cycle: peak base deflection double %.4e m, float %.4e m; t_in %.3f / %.3f s\n",
              d.peak_base_x_m, f.peak_base_x_m, d.t_in_s, f.t_in_s);
  EXPECT_EQ(f.run_cycles, d.run_cycles);
  ASSERT_GT(d.peak_base_x_m, 1e-6);
  EXPECT_NEAR(f.peak_base_x_m, d.peak_base_x_m, 0.05 * d.peak_base_x_m);
  ASSERT_GT(f.t_in_s, 0.0);
  EXPECT_NEAR(f.t_in_s, d.t_in_s, 0.010);
}

// Joint-state observer: a double integrator driven by a known acceleration (the
// reference whose torque acted), encoder and velocity quantised at the CAN resolutions;
// the estimate must beat the raw quantisation (what the law got before the observer).
TEST(JointObserver, BeatsTheRawQuantisationOnAKnownMotion) {
  const fw::EstimatorParams<double> p{};
  const fw::ObserverDesign d = fw::design_joint_observer(p);
  ASSERT_TRUE(d.ok);
  // constexpr design == run-time design (one design function)
  constexpr fw::ObserverDesign dc = fw::design_joint_observer(fw::EstimatorParams<double>{});
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) EXPECT_EQ(dc.gain[i][j], d.gain[i][j]);
  fw::JointObserver<double> o;
  ASSERT_TRUE(o.init(d, true));
  const double lsb_q = hal::units::kRadPerCount;
  const double lsb_v = hal::units::kRadPerSecPerLsb;
  auto accel = [](double t) { return 1.5 * std::sin(3.0 * t) + 0.7 * std::sin(11.0 * t + 0.4); };
  const double dt = 1e-3;
  const int sub = 50;
  double q = 0.3;
  double v = 0.0;
  double se_q = 0;
  double se_v = 0;
  double sr_q = 0;
  double sr_v = 0;
  int n = 0;
  fw::Vec3<double> u = fw::Vec3<double>::Zero();  // the acceleration over the interval that just ended
  for (int k = 0; k < 3000; ++k) {
    const fw::Vec3<double> qm = fw::Vec3<double>::Constant(std::round(q / lsb_q) * lsb_q);
    const fw::Vec3<double> vm = fw::Vec3<double>::Constant(std::round(v / lsb_v) * lsb_v);
    const fw::JointEstimate<double> e = o.update(0x7, qm, vm, u);
    if (k > 200) {
      se_q += (e.q_rad[0] - q) * (e.q_rad[0] - q);
      se_v += (e.qd_rad_s[0] - v) * (e.qd_rad_s[0] - v);
      sr_q += (qm[0] - q) * (qm[0] - q);
      sr_v += (vm[0] - v) * (vm[0] - v);
      ++n;
    }
    // the interval [k, k+1): the acceleration the drives realise, sampled at its start
    // (the torque is held over the period), integrated finely
    const double a = accel(k * dt);
    for (int s = 0; s < sub; ++s) {
      const double h = dt / sub;
      q += v * h + 0.5 * a * h * h;
      v += a * h;
    }
    u = fw::Vec3<double>::Constant(a);
  }
  const double rq = std::sqrt(se_q / n);
  const double rv = std::sqrt(se_v / n);
  const double raw_q = std::sqrt(sr_q / n);
  const double raw_v = std::sqrt(sr_v / n);
  std::printf("joint observer: RMS error q %.3g rad (raw %.3g), qd %.3g rad/s (raw %.3g)\n", rq, raw_q, rv, raw_v);
  EXPECT_LT(rq, 0.5 * raw_q);
  EXPECT_LT(rv, 0.8 * raw_v);
}

TEST(JointObserver, DisabledPassesTheMeasurementsThrough) {
  fw::EstimatorParams<double> p{};
  p.joint_observer = false;
  const fw::Estimators<double> e = fw::make_estimators(fw::ArmParams<double>{}, p);
  ASSERT_TRUE(e.ok);
  fw::JointObserver<double> o = e.joints;
  const fw::Vec3<double> q(0.1, 0.2, 0.3);
  const fw::Vec3<double> v(0.01, -0.02, 0.03);
  const fw::Vec3<double> u(5.0, 5.0, 5.0);
  for (int k = 0; k < 3; ++k) {
    const fw::JointEstimate<double> r = o.update(0x7, q, v, u);
    EXPECT_EQ(r.q_rad, q);
    EXPECT_EQ(r.qd_rad_s, v);
  }
}
