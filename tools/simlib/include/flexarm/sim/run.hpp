// The closed-loop run: plant measurement -> fw::control_step<S> at 1 kHz (S: the
// controller scalar, SimConfig::scalar; the plant stays double) ->
// transport -> plant.step(tau, 1e-3), for the motion plus hold_s after its (possibly
// re-planned) end. Stops cleanly on a controller fault or a plant failure.
// Deterministic: the same SimConfig gives bit-identical results.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "flexarm/sim/config.hpp"
#include "flexarm/sim/plant.hpp"

namespace flexarm::sim {

/// One control cycle: every signal of the paper's Figs. 3, 4, 6, 7 and a few more.
/// Kinematic signals are computed from the measured state (fw::compute_model), so they
/// are valid on the fault cycle too; beta, s, mode, flags and tau come from the controller.
struct Sample {
  double t_s = 0.0;
  double com_vx_m_s = 0.0;      ///< CoM x speed relative to the base, l_m / m_tot (Fig. (a) upper)
  double com_vx_abs_m_s = 0.0;  ///< absolute CoM x speed: base speed + com_vx
  double base_x_m = 0.0;        ///< base deflection (Fig. (a) lower)
  double base_v_m_s = 0.0;
  double base_a_m_s2 = 0.0;  ///< true base acceleration (measurement)
  double det_a = 0.0;        ///< det A (Fig. (b) upper)
  double beta = 0.0;         ///< beta used by the controller (Fig. (b) lower)
  Joint3 q_rad{};
  Joint3 qd_rad_s{};        ///< joint speeds (Fig. (c))
  Joint3 tau_Nm{};          ///< commanded torques (Fig. (d))
  Joint3 tau_applied_Nm{};  ///< torques the plant received this period (transport)
  double tip_x_m = 0.0;     ///< absolute tip x
  double tip_y_m = 0.0;
  double tip_y_error_m = 0.0;  ///< tip y - path y (Fig. (e) upper)
  double tip_vx_m_s = 0.0;     ///< absolute tip x speed (Fig. (e) lower)
  double s = 0.0;              ///< path parameter
  int mode = 0;                ///< fw::Mode
  std::uint32_t flags = 0;     ///< fw::flag bits
};

struct Interval {
  double t_in_s = 0.0;
  double t_out_s = -1.0;  ///< -1: still inside at the end of the run
  int sign_changes = 0;   ///< det A sign changes while inside
};

struct Summary {
  std::string scenario;
  std::string profile;
  std::string strategy;
  std::string plant;
  std::string transport;
  std::string scalar = "double";  ///< the controller's scalar (SimConfig::scalar)
  double duration_s = 0.0;
  double path_length_m = 0.0;
  double hold_s = 0.0;
  double simulated_s = 0.0;
  std::int64_t cycles = 0;
  double wall_s = 0.0;
  double peak_base_deflection_m = 0.0;
  double rms_base_deflection_m = 0.0;
  double peak_base_accel_m_s2 = 0.0;
  std::optional<double> t_in_s;         ///< first neighbourhood entry
  std::optional<double> t_out_s;        ///< exit of that first entry
  std::vector<Interval> neighbourhood;  ///< every [t_in, t_out] interval
  int det_a_sign_changes = 0;
  int sign_changes_outside = 0;          ///< det A sign changes outside every neighbourhood
  int sign_changes_after_last_exit = 0;  ///< of those, after the exit of the latest neighbourhood
  double max_tip_y_error_m = 0.0;
  double final_tip_error_m = 0.0;  ///< |tip - path end| at the end of the run
  Joint3 peak_torque_Nm{};
  Joint3 peak_torque_rate_Nm_s{};
  double motion_time_s = 0.0;        ///< end of the (re-planned) motion
  double final_com_speed_m_s = 0.0;  ///< com_vx at the end of the run
  std::optional<std::string> fault;  ///< controller fault message (fw::fault_message) or plant failure
  std::optional<double> fault_time_s;
  /// The fold plan's gains c_0..c_{n-1}, c_after (scenario.fold_plan); empty: no plan.
  std::vector<double> fold_anticipation;
  /// Every controller parameter by its visit_params / visit_enum_params name.
  std::vector<std::pair<std::string, double>> parameters;
  /// det A changed sign exactly once and the run ended without fault.
  bool crossed_cleanly() const { return det_a_sign_changes == 1 && !fault.has_value(); }
  /// Every fold crossed cleanly (the fold planner's criterion, docs/interpretation.md
  /// 3.5): no fault, at least one neighbourhood, each closed with exactly one det A sign
  /// change inside it, and none outside.
  bool crossed_every_fold_cleanly() const;
};

struct RunResult {
  Summary summary;
  std::vector<Sample> samples;  ///< empty unless SimConfig::record_timeseries
  std::string error;            ///< set if the run could not start (plant failed to load)
  bool ok() const { return error.empty(); }
};

/// Runs the configured scenario on the configured plant (make_plant).
RunResult run_scenario(const SimConfig& cfg);
/// Runs on a given plant (reset by the run).
RunResult run_scenario(const SimConfig& cfg, Plant& plant);

}  // namespace flexarm::sim
