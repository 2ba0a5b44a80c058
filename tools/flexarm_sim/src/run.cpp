// The closed-loop run loop (see run.hpp).
#include "flexarm/sim/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
// WORKAROUND: fw/model.hpp calls Vec3::cross() but fw/types.hpp includes only <Eigen/Core>
// (declaration only); the definition is in <Eigen/Geometry>. Remove once types.hpp includes it.
#include <Eigen/Geometry>

#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/model.hpp"

namespace flexarm::sim {
namespace {

fw::Measurement<double> measure(const PlantState& ps) {
  fw::Measurement<double> m{};
  for (int i = 0; i < 3; ++i) {
    m.q_rad[i] = ps.q_rad[static_cast<std::size_t>(i)];
    m.qd_rad_s[i] = ps.qd_rad_s[static_cast<std::size_t>(i)];
  }
  m.base_deflection_m = ps.base_x_m;
  m.base_velocity_m_s = ps.base_v_m_s;
  m.base_accel_m_s2 = ps.base_a_m_s2;  // the plant's true value (no estimator yet)
  return m;
}

int sign_of(double v) { return v > 0.0 ? 1 : (v < 0.0 ? -1 : 0); }

}  // namespace

RunResult run_scenario(const SimConfig& cfg) {
  std::string err;
  std::unique_ptr<Plant> plant = make_plant(cfg, err);
  if (!plant) {
    RunResult r;
    r.error = err.empty() ? "plant could not be created" : err;
    return r;
  }
  return run_scenario(cfg, *plant);
}

RunResult run_scenario(const SimConfig& cfg, Plant& plant) {
  const auto wall0 = std::chrono::steady_clock::now();
  RunResult r;
  Summary& s = r.summary;
  s.scenario = cfg.scenario_name;
  s.profile = std::string(profile_name(cfg.profile));
  s.strategy = std::string(strategy_name(cfg.scenario.strategy));
  s.plant = plant.name();
  s.transport = std::string(transport_name(cfg.transport.kind));
  s.duration_s = cfg.scenario.duration_s;
  s.path_length_m = cfg.scenario.path_length_m;
  s.hold_s = cfg.hold_s;
  {
    fw::ControlParams<double> cp = cfg.control;
    fw::visit_params(cp, [&](const char* name, double& v, double, double, const char*) { s.parameters.emplace_back(name, v); });
    fw::visit_enum_params(cp, [&](const char* name, int& v, int, int, const char*) {
      s.parameters.emplace_back(name, static_cast<double>(v));
    });
  }

  const double dt = cfg.control_period_s;
  Joint3 q0{};
  for (std::size_t i = 0; i < 3; ++i) q0[i] = cfg.scenario.q0_rad[static_cast<int>(i)];
  plant.reset(q0, 0.0, 0.0);
  PlantState ps = plant.state();
  fw::ControllerState<double> st = fw::control_init(cfg.arm, cfg.scenario, measure(ps));
  const fw::Vec2<double> path_end = st.path.start_m + st.path.length_m * st.path.direction;
  const double path_y = st.path.start_m.y();
  Transport transport(cfg.transport);

  if (cfg.record_timeseries) {
    r.samples.reserve(static_cast<std::size_t>((cfg.scenario.duration_s + cfg.hold_s) / dt) + 2);
  }
  // A re-plan can move the end of motion; the hold counts from the latest end. The cap
  // only guards against an ever-moving end.
  const double t_cap = cfg.scenario.duration_s + cfg.hold_s + 1000.0;
  double sum_sq = 0.0;
  int prev_sign = 0;
  Joint3 prev_tau{};
  bool have_prev_tau = false;
  fw::Mode prev_mode = fw::Mode::kVibrationSuppression;
  Sample last{};

  for (std::int64_t k = 0;; ++k) {
    const double t = static_cast<double>(k) * dt;
    const double motion_end = std::max(cfg.scenario.duration_s, st.plan.t0_s + st.plan.duration_s);
    if (t > motion_end + cfg.hold_s + 0.5 * dt || t > t_cap) break;

    const fw::Measurement<double> meas = measure(ps);
    const fw::ControlOutput<double> out = fw::control_step(cfg.arm, cfg.control, st, meas, t);
    const fw::ModelTerms<double> m = fw::compute_model(cfg.arm, meas.q_rad, meas.qd_rad_s);
    const bool faulted = out.mode == fw::Mode::kFault;

    Sample x{};
    x.t_s = t;
    x.com_vx_m_s = m.coupling_momentum_Ns / m.m_tot;
    x.com_vx_abs_m_s = ps.base_v_m_s + x.com_vx_m_s;
    x.base_x_m = ps.base_x_m;
    x.base_v_m_s = ps.base_v_m_s;
    x.base_a_m_s2 = ps.base_a_m_s2;
    x.det_a = m.det_a;
    x.beta = out.beta;
    x.q_rad = ps.q_rad;
    x.qd_rad_s = ps.qd_rad_s;
    for (std::size_t i = 0; i < 3; ++i) x.tau_Nm[i] = out.tau_Nm[static_cast<int>(i)];
    const fw::Vec2<double> tip = m.tip_m + fw::Vec2<double>(ps.base_x_m, 0.0);
    const fw::Vec2<double> tip_v = m.je * meas.qd_rad_s + fw::Vec2<double>(ps.base_v_m_s, 0.0);
    x.tip_x_m = tip.x();
    x.tip_y_m = tip.y();
    x.tip_y_error_m = tip.y() - path_y;
    x.tip_vx_m_s = tip_v.x();
    x.s = faulted ? (last.s) : out.s;
    x.mode = static_cast<int>(out.mode);
    x.flags = st.flags;

    // --- metrics ---
    s.peak_base_deflection_m = std::max(s.peak_base_deflection_m, std::abs(x.base_x_m));
    s.peak_base_accel_m_s2 = std::max(s.peak_base_accel_m_s2, std::abs(x.base_a_m_s2));
    sum_sq += x.base_x_m * x.base_x_m;
    s.max_tip_y_error_m = std::max(s.max_tip_y_error_m, std::abs(x.tip_y_error_m));
    const int sg = sign_of(x.det_a);
    if (sg != 0) {
      if (prev_sign != 0 && sg != prev_sign) ++s.det_a_sign_changes;
      prev_sign = sg;
    }
    if (out.mode == fw::Mode::kNeighbourhood && prev_mode != fw::Mode::kNeighbourhood) {
      s.neighbourhood.push_back({t, -1.0});
    } else if (out.mode == fw::Mode::kVibrationSuppression && prev_mode == fw::Mode::kNeighbourhood &&
               !s.neighbourhood.empty()) {
      s.neighbourhood.back().t_out_s = t;
    }
    prev_mode = out.mode;
    if (!faulted) {  // the fault's zero torque is not a commanded step
      for (std::size_t i = 0; i < 3; ++i) {
        s.peak_torque_Nm[i] = std::max(s.peak_torque_Nm[i], std::abs(x.tau_Nm[i]));
        if (have_prev_tau) {
          s.peak_torque_rate_Nm_s[i] = std::max(s.peak_torque_rate_Nm_s[i], std::abs(x.tau_Nm[i] - prev_tau[i]) / dt);
        }
      }
      prev_tau = x.tau_Nm;
      have_prev_tau = true;
    }
    ++s.cycles;

    if (faulted) {
      s.fault = fw::fault_message(out.fault);
      s.fault_time_s = t;
      last = x;
      if (cfg.record_timeseries) r.samples.push_back(x);
      break;
    }
    x.tau_applied_Nm = transport.apply(x.tau_Nm);
    last = x;
    if (cfg.record_timeseries) r.samples.push_back(x);
    const std::string perr = plant.step(x.tau_applied_Nm, dt);
    if (!perr.empty()) {
      s.fault = perr;
      s.fault_time_s = t;
      break;
    }
    ps = plant.state();
  }

  const double n = static_cast<double>(std::max<std::int64_t>(s.cycles, 1));
  s.rms_base_deflection_m = std::sqrt(sum_sq / n);
  s.simulated_s = last.t_s;
  if (!s.neighbourhood.empty()) {
    s.t_in_s = s.neighbourhood.front().t_in_s;
    if (s.neighbourhood.front().t_out_s >= 0.0) s.t_out_s = s.neighbourhood.front().t_out_s;
  }
  s.final_tip_error_m = std::hypot(last.tip_x_m - path_end.x(), last.tip_y_m - path_end.y());
  s.final_com_speed_m_s = last.com_vx_m_s;
  s.motion_time_s = st.plan.t0_s + st.plan.duration_s;
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

}  // namespace flexarm::sim
