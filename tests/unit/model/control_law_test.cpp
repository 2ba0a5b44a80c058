// Control-law checks (paper eqs. (12)-(18)): the closed-loop base acceleration under
// beta = 1/det A, the neighbourhood entry/exit thresholds, faults, float vs double.
#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "flexarm/fw/control_law.hpp"
#include "model_rk4.hpp"

namespace fw = flexarm::fw;
using V3 = fw::Vec3<double>;

namespace {

const fw::ArmParams<double> kArm{};

fw::Measurement<double> meas_at(const V3& q, const V3& qd, double xb = 0, double vb = 0, double ab = 0) {
  fw::Measurement<double> m;
  m.q_rad = q;
  m.qd_rad_s = qd;
  m.base_deflection_m = xb;
  m.base_velocity_m_s = vb;
  m.base_accel_m_s2 = ab;
  return m;
}

fw::ControllerState<double> fresh(fw::Strategy s = fw::Strategy::kVibrationSuppressionOff) {
  fw::ScenarioParams<double> sc{};
  sc.strategy = s;
  return fw::control_init(kArm, sc, meas_at(sc.q0_rad, V3(V3::Zero())));
}

}  // namespace

// With beta = 1/det A the imposed force is exactly w_m^r = g_b v_b, so the base obeys
// H_b a_b + (d_b + g_b) v_b + k_b x_b = 0 whatever the arm does (eq. (2), (3), (11)).
TEST(ControlLaw, VibrationSuppressionGivesAnalyticBaseAcceleration) {
  fw::ControlParams<double> cp = fw::robust_profile<double>();
  cp.beta_max_inv_kgm3 = 0;   // beta = 1/det A exactly
  cp.momentum_bleed_1_s = 0;  // w_m^r = g_b v_b
  cp.torque_limit_Nm = 1e9;
  cp.entry_beta_inv_kgm3 = 0;
  cp.entry_base_accel_m_s2 = 1e9;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  int checked = 0;
  for (int i = 0; i < 300; ++i) {
    const V3 q(0.3 * u(rng), 0.35 + 0.3 * u(rng), 0.35 + 0.3 * u(rng));
    const V3 qd(0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng));
    const double xb = 1e-3 * u(rng);
    const double vb = 1e-2 * u(rng);
    auto st = fresh();
    const auto out = fw::control_step(kArm, cp, st, meas_at(q, qd, xb, vb), 0.5);
    ASSERT_EQ(out.fault, fw::Fault::kNone);
    flexarm::test::FullState s;
    s.q = q;
    s.qd = qd;
    s.xb = xb;
    s.vb = vb;
    const Eigen::Vector4d acc = flexarm::test::model_accel(kArm, s, out.tau_Nm);
    const double hb = fw::base_inertia_kg(kArm);
    const double expected = -(kArm.base_stiffness_N_m * xb + (kArm.base_damping_Ns_m + cp.gb_Ns_m) * vb) / hb;
    EXPECT_NEAR(acc[0], expected, 1e-9 * (1 + std::abs(expected)));
    // The closed form of the algebraic loop predicted the same base acceleration,
    // and the joints accelerate as referenced (computed torque, perfect model).
    EXPECT_NEAR(out.base_accel_used_m_s2, acc[0], 1e-9 * (1 + std::abs(expected)));
    EXPECT_NEAR((acc.tail<3>() - out.qdd_ref_rad_s2).norm(), 0.0, 1e-6 * (1 + out.qdd_ref_rad_s2.norm()));
    ++checked;
  }
  EXPECT_EQ(checked, 300);
}

// The tip accelerates as eq. (14) asks, in both resolutions (eq. (13) and eq. (18)).
TEST(ControlLaw, TipAccelerationFollowsReference) {
  fw::ControlParams<double> cp = fw::robust_profile<double>();
  cp.torque_limit_Nm = 1e9;  // the state is off the path: large feedback
  cp.entry_beta_inv_kgm3 = 0;
  cp.entry_base_accel_m_s2 = 1e9;
  auto st = fresh();
  const V3 q(0.05, 0.3, 0.4);
  const V3 qd(0.01, -0.02, 0.03);
  const auto out = fw::control_step(kArm, cp, st, meas_at(q, qd, 2e-4, 1e-3), 1.0);
  ASSERT_EQ(out.fault, fw::Fault::kNone);
  const auto m = fw::compute_model(kArm, q, qd);
  const fw::Vec2<double> tip_acc =
      m.je * out.qdd_ref_rad_s2 + m.je_dot_qd + fw::Vec2<double>(out.base_accel_used_m_s2, 0);
  const auto p = fw::evaluate(st.plan, 1.0);
  const auto d = fw::tip_target(st.path, p);
  const fw::Vec2<double> ref(
      d.a_m_s2.x() + cp.kd_x_1_s * (d.v_m_s.x() - out.tip_v_m_s.x()) + cp.kp_x_1_s2 * (d.x_m.x() - out.tip_m.x()),
      d.a_m_s2.y() + cp.kd_y_1_s * (d.v_m_s.y() - out.tip_v_m_s.y()) + cp.kp_y_1_s2 * (d.x_m.y() - out.tip_m.y()));
  EXPECT_NEAR((tip_acc - ref).norm(), 0.0, 1e-9 * (1 + ref.norm()));
}

TEST(ControlLaw, EntryOnBaseAccelerationThreshold) {
  fw::ControlParams<double> cp = fw::robust_profile<double>();
  cp.torque_limit_Nm = 1e9;  // the arm is held at q0 while the plan moves on
  cp.entry_beta_inv_kgm3 = 0;
  const fw::ScenarioParams<double> sc{};
  const double a_max = cp.entry_base_accel_m_s2;
  auto below = fresh();
  EXPECT_EQ(fw::control_step(kArm, cp, below, meas_at(sc.q0_rad, V3::Zero(), 0, 0, 0.999 * a_max), 0.5).mode,
            fw::Mode::kVibrationSuppression);
  auto above = fresh();
  const auto o = fw::control_step(kArm, cp, above, meas_at(sc.q0_rad, V3::Zero(), 0, 0, -1.001 * a_max), 0.5);
  EXPECT_EQ(o.mode, fw::Mode::kNeighbourhood);
  EXPECT_NE(o.flags & fw::flag::kEnteredOnAccel, 0U);
  EXPECT_DOUBLE_EQ(above.t_in_s, 0.5);
  EXPECT_EQ(o.beta, 0.0);  // vibration suppression switched off inside (Figs. 4, 6)
  // Not before the guard time.
  auto early = fresh();
  EXPECT_EQ(
      fw::control_step(kArm, cp, early, meas_at(sc.q0_rad, V3::Zero(), 0, 0, 10 * a_max), 0.5 * cp.entry_guard_s).mode,
      fw::Mode::kVibrationSuppression);
}

TEST(ControlLaw, EntryOnBetaAndExitAfterCrossingBack) {
  fw::ControlParams<double> cp = fw::robust_profile<double>();
  cp.torque_limit_Nm = 1e9;
  cp.entry_base_accel_m_s2 = 1e9;
  const fw::ScenarioParams<double> sc{};
  const double inv_det = 1.0 / std::abs(fw::compute_model(kArm, sc.q0_rad, V3(V3::Zero())).det_a);
  const auto m0 = meas_at(sc.q0_rad, V3(V3::Zero()));
  cp.entry_beta_inv_kgm3 = 1.001 * inv_det;
  auto st = fresh();
  EXPECT_EQ(fw::control_step(kArm, cp, st, m0, 0.5).mode, fw::Mode::kVibrationSuppression);
  cp.entry_beta_inv_kgm3 = 0.999 * inv_det;
  const auto in = fw::control_step(kArm, cp, st, m0, 0.6);
  ASSERT_EQ(in.mode, fw::Mode::kNeighbourhood);
  EXPECT_NE(in.flags & fw::flag::kEnteredOnBeta, 0U);
  // Exit needs |beta| to pass the exit threshold inside first (armed), then fall below.
  cp.exit_beta_inv_kgm3 = 1.01 * inv_det;
  EXPECT_EQ(fw::control_step(kArm, cp, st, m0, 0.61).mode, fw::Mode::kNeighbourhood);  // not armed
  cp.exit_beta_inv_kgm3 = 0.99 * inv_det;
  const auto armed = fw::control_step(kArm, cp, st, m0, 0.62);
  EXPECT_EQ(armed.mode, fw::Mode::kNeighbourhood);
  EXPECT_NE(armed.flags & fw::flag::kExitArmed, 0U);
  cp.exit_beta_inv_kgm3 = 1.01 * inv_det;
  EXPECT_EQ(fw::control_step(kArm, cp, st, m0, 0.63).mode, fw::Mode::kVibrationSuppression);
  EXPECT_DOUBLE_EQ(st.t_out_s, 0.63);
  // max_entries = 1: no second neighbourhood.
  cp.entry_beta_inv_kgm3 = 0.5 * inv_det;
  EXPECT_EQ(fw::control_step(kArm, cp, st, m0, 0.7).mode, fw::Mode::kVibrationSuppression);
}

TEST(ControlLaw, MomentumConservationHoldsComSpeedAndReplansAtExit) {
  fw::ControlParams<double> cp = fw::robust_profile<double>();
  cp.torque_limit_Nm = 1e9;
  cp.hold_ramp_s = 0;
  cp.entry_base_accel_m_s2 = 1e9;
  const fw::ScenarioParams<double> sc{};
  const V3 q = sc.q0_rad;
  const V3 qd(0.01, -0.05, 0.08);
  const auto m = fw::compute_model(kArm, q, qd);
  const double inv_det = 1.0 / std::abs(m.det_a);
  cp.entry_beta_inv_kgm3 = 0.5 * inv_det;
  auto st = fresh(fw::Strategy::kMomentumConservation);
  const auto in = fw::control_step(kArm, cp, st, meas_at(q, qd), 1.0);
  ASSERT_EQ(in.mode, fw::Mode::kNeighbourhood);
  // Sampled hold: v_cx_bar = v_cx(t_in), so the CoM is not accelerated (eq. (15), (16)):
  // h_bm qdd + hdot_bm qdot = m_tot k_m (v_cx_bar - v_cx) = 0.
  EXPECT_NEAR(m.h_bm.dot(in.qdd_ref_rad_s2.transpose()) + m.h_bm_dot_qd, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(st.vcx_hold_m_s, m.coupling_momentum_Ns / m.m_tot);
  // Exit: the re-plan starts from the measured path state (continuous in s and sdot).
  cp.exit_beta_inv_kgm3 = 0.4 * inv_det;
  (void)fw::control_step(kArm, cp, st, meas_at(q, qd), 1.001);  // arms (|beta| > exit)
  cp.exit_beta_inv_kgm3 = 2.0 * inv_det;
  const auto out = fw::control_step(kArm, cp, st, meas_at(q, qd), 1.002);
  ASSERT_EQ(out.mode, fw::Mode::kVibrationSuppression);
  ASSERT_NE(out.flags & fw::flag::kReplanned, 0U);
  const auto proj =
      fw::project_onto_path(st.path, out.tip_m, out.tip_v_m_s, fw::Vec2<double>(fw::Vec2<double>::Zero()));
  const auto p = fw::evaluate(st.plan, 1.002);
  EXPECT_NEAR(p.s, proj.s, 1e-12);
  EXPECT_NEAR(p.sd_1_s, proj.sd_1_s, 1e-12);
  EXPECT_NEAR(fw::evaluate(st.plan, st.plan_end_s).s, 1.0, 1e-12);
}

TEST(ControlLaw, FaultsAreLatchedWithZeroTorque) {
  const fw::ControlParams<double> cp = fw::robust_profile<double>();
  const fw::ScenarioParams<double> sc{};
  auto st = fresh();
  auto bad = meas_at(sc.q0_rad, V3(V3::Zero()));
  bad.qd_rad_s[1] = std::numeric_limits<double>::quiet_NaN();
  const auto o = fw::control_step(kArm, cp, st, bad, 0.2);
  EXPECT_EQ(o.mode, fw::Mode::kFault);
  EXPECT_EQ(o.fault, fw::Fault::kNonFiniteInput);
  EXPECT_EQ(o.tau_Nm, V3(V3::Zero()));
  // Latched: a good measurement does not clear it.
  const auto o2 = fw::control_step(kArm, cp, st, meas_at(sc.q0_rad, V3(V3::Zero())), 0.201);
  EXPECT_EQ(o2.fault, fw::Fault::kNonFiniteInput);
  EXPECT_EQ(o2.tau_Nm, V3(V3::Zero()));

  fw::ControlParams<double> tight = cp;
  tight.torque_limit_Nm = 1e-9;
  auto st2 = fresh();
  EXPECT_EQ(fw::control_step(kArm, tight, st2, meas_at(sc.q0_rad, V3(0.5, 0.5, 0.5)), 0.2).fault,
            fw::Fault::kTorqueLimit);
  auto st3 = fresh();
  EXPECT_EQ(fw::control_step(kArm, cp, st3, meas_at(sc.q0_rad, V3(0, 2 * cp.joint_speed_limit_rad_s, 0)), 0.2).fault,
            fw::Fault::kJointSpeedLimit);
  auto st4 = fresh();
  EXPECT_EQ(fw::control_step(kArm, cp, st4, meas_at(sc.q0_rad, V3::Zero(), 2 * cp.base_deflection_limit_m), 0.2).fault,
            fw::Fault::kBaseDeflectionLimit);
  EXPECT_STRNE(fw::fault_message(fw::Fault::kTorqueLimit), "unknown");
}

namespace {
/// Every member of ControlOutput, with the bits of the floating-point ones.
template <class S> void expect_same_output(const fw::ControlOutput<S>& a, const fw::ControlOutput<S>& b) {
  const auto bits = [](S x) { return std::bit_cast<std::uint64_t>(static_cast<double>(x)); };
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(bits(a.tau_Nm[i]), bits(b.tau_Nm[i])) << i;
    EXPECT_EQ(bits(a.qdd_ref_rad_s2[i]), bits(b.qdd_ref_rad_s2[i])) << i;
  }
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(bits(a.tip_m[i]), bits(b.tip_m[i])) << i;
    EXPECT_EQ(bits(a.tip_v_m_s[i]), bits(b.tip_v_m_s[i])) << i;
    EXPECT_EQ(bits(a.tip_desired_m[i]), bits(b.tip_desired_m[i])) << i;
  }
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.fault, b.fault);
  EXPECT_EQ(a.flags, b.flags);
  EXPECT_EQ(bits(a.det_a), bits(b.det_a));
  EXPECT_EQ(bits(a.beta), bits(b.beta));
  EXPECT_EQ(bits(a.com_speed_m_s), bits(b.com_speed_m_s));
  EXPECT_EQ(bits(a.base_accel_used_m_s2), bits(b.base_accel_used_m_s2));
  EXPECT_EQ(bits(a.s), bits(b.s));
}
/// An output with no member at its default (what the report held from another cycle).
template <class S> fw::ControlOutput<S> stale_output() {
  fw::ControlOutput<S> o;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  o.tau_Nm.setConstant(nan);
  o.mode = fw::Mode::kNeighbourhood;
  o.fault = fw::Fault::kTorqueLimit;
  o.flags = 0xFFFFFFFFU;
  o.det_a = o.beta = o.com_speed_m_s = o.base_accel_used_m_s2 = o.s = nan;
  o.tip_m.setConstant(nan);
  o.tip_v_m_s.setConstant(nan);
  o.tip_desired_m.setConstant(nan);
  o.qdd_ref_rad_s2.setConstant(nan);
  return o;
}
}  // namespace

namespace {
template <class S> void expect_all_finite_is_each_isfinite() {
  const S specials[] = {S(0),
                        -S(0),
                        S(1),
                        S(-2.5),
                        std::numeric_limits<S>::max(),
                        std::numeric_limits<S>::lowest(),
                        std::numeric_limits<S>::denorm_min(),
                        std::numeric_limits<S>::infinity(),
                        -std::numeric_limits<S>::infinity(),
                        std::numeric_limits<S>::quiet_NaN(),
                        -std::numeric_limits<S>::quiet_NaN()};
  // Ten values as in control_step: each special in each slot, the others finite, and
  // pairs of specials (an infinity of each sign, or one with a NaN, in two slots).
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (int n = 0; n < 3000; ++n) {
    std::array<S, 10> v{};
    for (S& x : v) x = S(u(rng));
    v[static_cast<std::size_t>(n % 10)] = specials[static_cast<std::size_t>(n % 11)];
    if (n % 3 == 0) v[static_cast<std::size_t>((n / 10) % 10)] = specials[static_cast<std::size_t>((n / 7) % 11)];
    bool want = true;
    for (const S x : v) want = want && std::isfinite(x);
    EXPECT_EQ(fw::all_finite<S>(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9]), want) << n;
  }
}
}  // namespace

TEST(ControlLaw, AllFiniteIsEachValueFinite) {
  expect_all_finite_is_each_isfinite<float>();
  expect_all_finite_is_each_isfinite<double>();
}

// control_step_into (the firmware cycle's form: the output made in its report) assigns
// every member whatever the output held, in a normal step, an early fault (a zero
// output) and a late one (the filled output, zero torque): the same as control_step.
TEST(ControlLaw, InPlaceStepAssignsEveryMemberOfTheOutput) {
  const fw::ControlParams<double> cp = fw::robust_profile<double>();
  fw::ControlParams<double> tight = cp;
  tight.torque_limit_Nm = 1e-9;
  fw::ControlParams<double> loose = cp;
  loose.torque_limit_Nm = 1e9;  // a state off the path: large feedback torques
  const fw::ScenarioParams<double> sc{};
  auto nan_meas = meas_at(sc.q0_rad, V3(V3::Zero()));
  nan_meas.base_velocity_m_s = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    const fw::ControlParams<double>* cp;
    fw::Measurement<double> meas;
    fw::Fault fault;
  };
  const Case cases[] = {{&loose, meas_at(sc.q0_rad, V3(0.01, -0.02, 0.03), 1e-5, 1e-4), fw::Fault::kNone},
                        {&cp, nan_meas, fw::Fault::kNonFiniteInput},
                        {&tight, meas_at(sc.q0_rad, V3(0.5, 0.5, 0.5)), fw::Fault::kTorqueLimit}};
  for (const Case& c : cases) {
    auto st_a = fresh();
    auto st_b = st_a;
    const auto m = fw::compute_model(kArm, c.meas.q_rad, c.meas.qd_rad_s);
    const fw::ControlOutput<double> want = fw::control_step(kArm, *c.cp, st_a, c.meas, 0.2, m);
    fw::ControlOutput<double> got = stale_output<double>();
    fw::control_step_into(kArm, *c.cp, st_b, c.meas, 0.2, m, got);
    EXPECT_EQ(want.fault, c.fault);
    expect_same_output(got, want);
    EXPECT_EQ(st_a.mode, st_b.mode);
    EXPECT_EQ(st_a.flags, st_b.flags);
  }
  // float too (the M4F image's scalar)
  const fw::ArmParams<float> armf{};
  fw::ControlParams<float> cpf = fw::robust_profile<float>();
  cpf.torque_limit_Nm = 1e9F;
  fw::ScenarioParams<float> scf{};
  fw::Measurement<float> mf{};
  mf.q_rad = scf.q0_rad;
  mf.qd_rad_s = fw::Vec3<float>(0.01F, -0.02F, 0.03F);
  mf.base_deflection_m = 1e-5F;
  auto sf_a = fw::control_init(armf, scf, mf);
  auto sf_b = sf_a;
  const auto mtf = fw::compute_model(armf, mf.q_rad, mf.qd_rad_s);
  const fw::ControlOutput<float> wantf = fw::control_step(armf, cpf, sf_a, mf, 0.2F, mtf);
  fw::ControlOutput<float> gotf = stale_output<float>();
  fw::control_step_into(armf, cpf, sf_b, mf, 0.2F, mtf, gotf);
  EXPECT_EQ(wantf.fault, fw::Fault::kNone);
  expect_same_output(gotf, wantf);
}

// Documented tolerance (docs/interpretation.md): float torques within 1e-3 relative of
// double (+1e-6 Nm absolute) where |det A| > 2e-5; closer to the fold det A itself loses
// float precision (its terms are ~1e-3, it is ~1e-5).
TEST(ControlLaw, FloatAgreesWithDoubleAwayFromTheFold) {
  fw::ControlParams<double> cpd = fw::robust_profile<double>();
  fw::ControlParams<float> cpf = fw::robust_profile<float>();
  cpd.torque_limit_Nm = 1e9;  // states off the path: large feedback torques
  cpf.torque_limit_Nm = 1e9F;
  const fw::ArmParams<float> armf{};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  int compared = 0;
  for (int i = 0; i < 400 && compared < 200; ++i) {
    const V3 q(0.1 * u(rng), 0.35 + 0.3 * u(rng), 0.35 + 0.5 * u(rng));
    const V3 qd(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng));
    if (std::abs(fw::compute_model(kArm, q, qd).det_a) < 2e-5) continue;
    auto sd = fresh();
    fw::ScenarioParams<float> scf{};
    scf.strategy = fw::Strategy::kVibrationSuppressionOff;
    fw::Measurement<float> m0f{};
    m0f.q_rad = scf.q0_rad;
    auto sf = fw::control_init(armf, scf, m0f);
    const auto od = fw::control_step(kArm, cpd, sd, meas_at(q, qd, 1e-5, 1e-4), 1.0);
    fw::Measurement<float> mf{};
    mf.q_rad = q.cast<float>();
    mf.qd_rad_s = qd.cast<float>();
    mf.base_deflection_m = 1e-5F;
    mf.base_velocity_m_s = 1e-4F;
    const auto of = fw::control_step(armf, cpf, sf, mf, 1.0F);
    ASSERT_EQ(od.fault, fw::Fault::kNone);
    ASSERT_EQ(of.fault, fw::Fault::kNone);
    EXPECT_NEAR((of.tau_Nm.cast<double>() - od.tau_Nm).norm(), 0.0, 1e-3 * od.tau_Nm.norm() + 1e-6);
    ++compared;
  }
  EXPECT_EQ(compared, 200);
}
