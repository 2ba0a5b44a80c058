// Open-loop replay through other scalar families (see replay.hpp).
#include "flexarm/sim/replay.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/params_convert.hpp"
#include "flexarm/fw/scalar.hpp"
#include "flexarm/hal/units.hpp"
#include "flexarm/sim/ranged.hpp"
#include "flexarm/sim/scalar_convert.hpp"

namespace flexarm::sim {
namespace {

fw::Measurement<double> measurement_of(const Sample& s) {
  fw::Measurement<double> m{};
  for (int i = 0; i < 3; ++i) {
    m.q_rad[i] = s.q_rad[static_cast<std::size_t>(i)];
    m.qd_rad_s[i] = s.qd_rad_s[static_cast<std::size_t>(i)];
  }
  m.base_deflection_m = s.base_x_m;
  m.base_velocity_m_s = s.base_v_m_s;
  m.base_accel_m_s2 = s.base_a_m_s2;
  return m;
}

template <class T> T cv(double v) { return fw::from_double<T>(v); }

template <class S> fw::Quintic<S> convert_plan(const fw::Quintic<double>& q) {
  fw::Quintic<S> r{};
  r.t0_s = cv<fw::Time_s<S>>(q.t0_s);
  r.duration_s = cv<fw::Time_s<S>>(q.duration_s);
  if constexpr (fw::kFixedFormulas<S>) {
    // Boundary values of the double plan: s0, h = s(d) - s0, v0 d, a0 d^2.
    const double d = q.duration_s;
    double s1 = 0.0;
    double dp = 1.0;
    for (std::size_t i = 0; i < 6; ++i) {
      s1 += q.c[i] * dp;
      dp *= d;
    }
    r.s0 = cv<fw::PathParam_1<S>>(q.c[0]);
    r.h = cv<fw::PathParam_1<S>>(s1 - q.c[0]);
    r.v0_d = cv<fw::QuinticCoef_1<S>>(q.c[1] * d);
    r.a0_d2 = cv<fw::QuinticCoef_1<S>>(2.0 * q.c[2] * d * d);
  } else {
    for (std::size_t i = 0; i < 6; ++i) r.c[i] = cv<fw::QuinticCoef_1<S>>(q.c[i]);
  }
  r.inv_duration_1_s = cv<fw::InvTime_1_s<S>>(1.0 / q.duration_s);
  return r;
}

/// The double controller state in family S, field by field.
template <class S> fw::ControllerState<S> convert_state(const fw::ControllerState<double>& st) {
  fw::ControllerState<S> r{};
  r.scenario = fw::convert_params<S>(st.scenario);
  r.path.start_m = fw::Vec2<fw::Position_m<S>>(cv<fw::Position_m<S>>(st.path.start_m.x()),
                                               cv<fw::Position_m<S>>(st.path.start_m.y()));
  r.path.length_m = cv<fw::Position_m<S>>(st.path.length_m);
  r.path.direction =
      fw::Vec2<fw::Unit_1<S>>(cv<fw::Unit_1<S>>(st.path.direction.x()), cv<fw::Unit_1<S>>(st.path.direction.y()));
  r.plan = convert_plan<S>(st.plan);
  r.plan_end_s = cv<fw::Time_s<S>>(st.plan_end_s);
  r.mode = st.mode;
  r.fault = st.fault;
  r.flags = st.flags;
  r.t_in_s = cv<fw::Time_s<S>>(st.t_in_s);
  r.t_out_s = cv<fw::Time_s<S>>(st.t_out_s);
  r.vcx_hold_m_s = cv<fw::ComSpeed_m_s<S>>(st.vcx_hold_m_s);
  r.com_ref.t0_s = cv<fw::Time_s<S>>(st.com_ref.t0_s);
  r.com_ref.duration_s = cv<fw::Time_s<S>>(st.com_ref.duration_s);
  r.com_ref.from_m_s = cv<fw::ComSpeed_m_s<S>>(st.com_ref.from_m_s);
  r.com_ref.to_m_s = cv<fw::ComSpeed_m_s<S>>(st.com_ref.to_m_s);
  r.last_tip_accel_m_s2 = fw::Vec2<fw::TipAccel_m_s2<S>>(cv<fw::TipAccel_m_s2<S>>(st.last_tip_accel_m_s2.x()),
                                                         cv<fw::TipAccel_m_s2<S>>(st.last_tip_accel_m_s2.y()));
  r.entries = st.entries;
  return r;
}

/// Replays samples through control_step<double> and control_step<S>; f(out_double,
/// out_S, t) after each step. Stops after a double fault.
template <class S, class F>
void replay(const SimConfig& cfg, const std::vector<Sample>& samples, bool sync_state, F&& f) {
  const fw::ArmParams<S> arm = fw::convert_params<S>(cfg.arm);
  const fw::ControlParams<S> cp = fw::convert_params<S>(cfg.control);
  const fw::ScenarioParams<S> sc = fw::convert_params<S>(cfg.scenario);
  fw::ControllerState<double> std_{};
  fw::ControllerState<S> sts{};
  bool first = true;
  for (const Sample& smp : samples) {
    const fw::Measurement<double> md = measurement_of(smp);
    const fw::Measurement<S> ms = measurement_from_double<S>(md);
    if (first) {
      std_ = fw::control_init(cfg.arm, cfg.scenario, md);
      sts = fw::control_init(arm, sc, ms);
      first = false;
    }
    if (sync_state) sts = convert_state<S>(std_);
    const fw::ControlOutput<double> od = fw::control_step(cfg.arm, cfg.control, std_, md, smp.t_s);
    const fw::ControlOutput<S> os = fw::control_step(arm, cp, sts, ms, cv<fw::Time_s<S>>(smp.t_s));
    f(od, os, smp.t_s);
    if (od.mode == fw::Mode::kFault) break;
  }
}

}  // namespace

ReplayAccuracy replay_accuracy_fixed(const SimConfig& cfg, const std::vector<Sample>& samples, bool sync_state,
                                     const std::string& name) {
  ReplayAccuracy acc{};
  acc.run = name;
  acc.sync_state = sync_state;
  replay<fw::FixedPoint>(
      cfg, samples, sync_state,
      [&](const fw::ControlOutput<double>& od, const fw::ControlOutput<fw::FixedPoint>& ox, double t) {
        ++acc.steps;
        if (ox.mode == fw::Mode::kFault && !acc.fault && od.mode != fw::Mode::kFault) {
          acc.fault = std::string(fw::fault_message(ox.fault)) + " at t = " + std::to_string(t) + " s";
        }
        if (ox.mode != od.mode) ++acc.mode_mismatches;
        double d = 0.0;
        for (int i = 0; i < 3; ++i) d = std::max(d, std::fabs(od.tau_Nm[i] - fw::to_double(ox.tau_Nm[i])));
        if (std::fabs(od.det_a) > kFarDetA) {
          ++acc.far_steps;
          if (d <= hal::units::kTorqueNmPerLsb) ++acc.far_within_lsb;
          acc.max_far_Nm = std::max(acc.max_far_Nm, d);
        } else {
          acc.max_near_Nm = std::max(acc.max_near_Nm, d);
        }
      });
  return acc;
}

double RangeRow::range() const { return std::ldexp(1.0, 31 + fixed_exp); }
double RangeRow::lsb() const { return std::ldexp(1.0, fixed_exp); }
double RangeRow::headroom() const {
  return max_abs > 0.0 ? range() / max_abs : std::numeric_limits<double>::infinity();
}
bool RangeRow::exempt() const { return name == "InvDetA"; }

std::vector<RangeRow> measure_ranges(const std::vector<std::pair<SimConfig, std::vector<Sample>>>& runs) {
  reset_ranges();
  for (const auto& [cfg, samples] : runs) {
    replay<fw::RangedDouble>(cfg, samples, false, [](const auto&, const auto&, double) {});
  }
  std::vector<RangeRow> rows;
  for (const RangeEntry& e : range_registry()) {
    RangeRow r{};
    r.name = e.name;
    r.unit = e.unit;
    r.fixed_exp = e.fixed_exp;
    r.max_abs = e.stats->max_abs();
    r.min_abs_nonzero = e.stats->min_abs_nonzero;
    r.p01_abs = e.stats->percentile_abs(0.01);
    r.count = static_cast<unsigned long>(e.stats->count);
    rows.push_back(r);
  }
  return rows;
}

std::vector<std::pair<SimConfig, std::vector<Sample>>> sizing_runs(const std::vector<double>& lengths_mm,
                                                                   const std::vector<double>& durations_s,
                                                                   std::vector<std::string>* names) {
  std::vector<std::pair<SimConfig, std::vector<Sample>>> runs;
  auto run_one = [&](SimConfig cfg, const std::string& name) {
    cfg.record_timeseries = true;
    cfg.scalar = ScalarKind::kDouble;
    RunResult r = run_scenario(cfg);
    if (!r.ok()) throw ConfigError(name + ": " + r.error);
    runs.emplace_back(cfg, std::move(r.samples));
    if (names != nullptr) names->push_back(name);
  };
  for (const char* f : {"fig3", "fig4", "fig6", "fig7-com"}) {
    SimConfig cfg{};
    apply_toml_file(cfg, resolve_scenario_path(f));
    run_one(cfg, f);
  }
  for (const double d : durations_s) {
    for (const double l : lengths_mm) {
      SimConfig cfg{};
      apply_toml_file(cfg, resolve_scenario_path("fig7-com"));
      cfg.scenario.path_length_m = l * 1e-3;
      cfg.scenario.duration_s = d;
      run_one(cfg, "sweep " + std::to_string(static_cast<int>(l)) + " mm " + std::to_string(d) + " s");
    }
  }
  return runs;
}

}  // namespace flexarm::sim
