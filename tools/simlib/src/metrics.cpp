// The shared run recorder (see metrics.hpp).
#include "flexarm/sim/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "flexarm/fw/model.hpp"
#include "flexarm/sim/recorder.hpp"

namespace flexarm::sim {
namespace {

/// Attributes a det A sign change to the neighbourhood in progress or to the outside.
void count_sign_change(Summary& s, bool inside) {
  if (inside && !s.neighbourhood.empty()) {
    ++s.neighbourhood.back().sign_changes;
  } else {
    ++s.sign_changes_outside;
    if (!s.neighbourhood.empty()) ++s.sign_changes_after_last_exit;  // after its exit: not inside
  }
}
int sign_of(double v) { return v > 0.0 ? 1 : (v < 0.0 ? -1 : 0); }
}  // namespace

RunRecorder::RunRecorder(const SimConfig& cfg, std::string plant, std::string transport) : cfg_(cfg) {
  Summary& s = r_.summary;
  s.scenario = cfg.scenario_name;
  s.profile = std::string(profile_name(cfg.profile));
  s.strategy = std::string(strategy_name(cfg.scenario.strategy));
  s.plant = std::move(plant);
  s.transport = std::move(transport);
  s.scalar = std::string(scalar_name(cfg.scalar));
  s.duration_s = cfg.scenario.duration_s;
  s.path_length_m = cfg.scenario.path_length_m;
  s.hold_s = cfg.hold_s;
  const fw::FoldPlan<double>& plan = cfg.scenario.fold_plan;
  if (fw::fold_plan_active(plan))
    s.fold_anticipation.assign(plan.anticipation.begin(), plan.anticipation.begin() + plan.folds + 1);
  fw::ControlParams<double> cp = cfg.control;
  fw::visit_params(
      cp, [&](const char* name, double& v, double, double, const char*) { s.parameters.emplace_back(name, v); });
  fw::visit_enum_params(cp, [&](const char* name, int& v, int, int, const char*) {
    s.parameters.emplace_back(name, static_cast<double>(v));
  });
  if (cfg.timeseries_csv != nullptr) write_csv_header(*cfg.timeseries_csv);
  if (cfg.record_timeseries && cfg.timeseries_csv == nullptr && cfg.control_period_s > 0.0) {
    r_.samples.reserve(static_cast<std::size_t>((cfg.scenario.duration_s + cfg.hold_s) / cfg.control_period_s) + 2);
  }
}

void RunRecorder::begin_path(const fw::Vec2<double>& start_m, double length_m, const fw::Vec2<double>& direction) {
  path_end_ = start_m + length_m * direction;
  path_y_ = start_m.y();
}

const Sample& RunRecorder::record_double(double t_s, const fw::Measurement<double>& meas,
                                         const fw::ControlOutput<double>& out, std::uint32_t flags,
                                         const Joint3& tau_applied_Nm) {
  Summary& s = r_.summary;
  const fw::ModelTerms<double> m = fw::compute_model(cfg_.arm, meas.q_rad, meas.qd_rad_s);
  const bool faulted = out.mode == fw::Mode::kFault;
  Sample x{};
  x.t_s = t_s;
  x.com_vx_m_s = m.coupling_momentum_Ns / m.m_tot;
  x.com_vx_abs_m_s = meas.base_velocity_m_s + x.com_vx_m_s;
  x.base_x_m = meas.base_deflection_m;
  x.base_v_m_s = meas.base_velocity_m_s;
  x.base_a_m_s2 = meas.base_accel_m_s2;
  x.det_a = m.det_a;
  x.beta = out.beta;
  for (std::size_t i = 0; i < 3; ++i) {
    const int j = static_cast<int>(i);
    x.q_rad[i] = meas.q_rad[j];
    x.qd_rad_s[i] = meas.qd_rad_s[j];
    x.tau_Nm[i] = out.tau_Nm[j];
  }
  x.tau_applied_Nm = tau_applied_Nm;
  const fw::Vec2<double> tip = m.tip_m + fw::Vec2<double>(meas.base_deflection_m, 0.0);
  const fw::Vec2<double> tip_v = m.je * meas.qd_rad_s + fw::Vec2<double>(meas.base_velocity_m_s, 0.0);
  x.tip_x_m = tip.x();
  x.tip_y_m = tip.y();
  x.tip_y_error_m = tip.y() - path_y_;
  x.tip_vx_m_s = tip_v.x();
  x.s = faulted ? last_.s : out.s;
  x.mode = static_cast<int>(out.mode);
  x.flags = flags;

  s.peak_base_deflection_m = std::max(s.peak_base_deflection_m, std::abs(x.base_x_m));
  s.peak_base_accel_m_s2 = std::max(s.peak_base_accel_m_s2, std::abs(x.base_a_m_s2));
  sum_sq_ += x.base_x_m * x.base_x_m;
  s.max_tip_y_error_m = std::max(s.max_tip_y_error_m, std::abs(x.tip_y_error_m));
  const int sg = sign_of(x.det_a);
  bool sign_changed = false;
  if (sg != 0) {
    sign_changed = prev_sign_ != 0 && sg != prev_sign_;
    if (sign_changed) ++s.det_a_sign_changes;
    prev_sign_ = sg;
  }
  if (out.mode == fw::Mode::kNeighbourhood && prev_mode_ != fw::Mode::kNeighbourhood) {
    s.neighbourhood.push_back({t_s, -1.0});
    s.sign_changes_after_last_exit = 0;
  } else if (out.mode == fw::Mode::kVibrationSuppression && prev_mode_ == fw::Mode::kNeighbourhood &&
             !s.neighbourhood.empty()) {
    s.neighbourhood.back().t_out_s = t_s;
  }
  if (sign_changed) count_sign_change(s, out.mode == fw::Mode::kNeighbourhood);
  prev_mode_ = out.mode;
  if (!faulted) {  // the fault's zero torque is not a commanded step
    for (std::size_t i = 0; i < 3; ++i) {
      s.peak_torque_Nm[i] = std::max(s.peak_torque_Nm[i], std::abs(x.tau_Nm[i]));
      if (have_prev_tau_) {
        s.peak_torque_rate_Nm_s[i] =
            std::max(s.peak_torque_rate_Nm_s[i], std::abs(x.tau_Nm[i] - prev_tau_[i]) / cfg_.control_period_s);
      }
    }
    prev_tau_ = x.tau_Nm;
    have_prev_tau_ = true;
  }
  ++s.cycles;
  last_ = x;
  if (cfg_.timeseries_csv != nullptr) {
    write_csv_row(*cfg_.timeseries_csv, x);
  } else if (cfg_.record_timeseries) {
    r_.samples.push_back(x);
  }
  return last_;
}

void RunRecorder::set_fault(std::string message, double t_s) {
  r_.summary.fault = std::move(message);
  r_.summary.fault_time_s = t_s;
}

bool Summary::crossed_every_fold_cleanly() const {
  if (fault.has_value() || neighbourhood.empty() || sign_changes_outside != 0) return false;
  for (const Interval& iv : neighbourhood) {
    if (iv.sign_changes != 1 || iv.t_out_s < 0.0) return false;
  }
  return true;
}

RunResult RunRecorder::finish_double(double motion_end_s, double wall_s) {
  Summary& s = r_.summary;
  const double n = static_cast<double>(std::max<std::int64_t>(s.cycles, 1));
  s.rms_base_deflection_m = std::sqrt(sum_sq_ / n);
  s.simulated_s = last_.t_s;
  if (!s.neighbourhood.empty()) {
    s.t_in_s = s.neighbourhood.front().t_in_s;
    if (s.neighbourhood.front().t_out_s >= 0.0) s.t_out_s = s.neighbourhood.front().t_out_s;
  }
  s.final_tip_error_m = std::hypot(last_.tip_x_m - path_end_.x(), last_.tip_y_m - path_end_.y());
  s.final_com_speed_m_s = last_.com_vx_m_s;
  s.motion_time_s = motion_end_s;
  s.wall_s = wall_s;
  return std::move(r_);
}

}  // namespace flexarm::sim
