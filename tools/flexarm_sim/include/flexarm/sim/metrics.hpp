// One recorder for every closed-loop run (flexarm-sim's run loop, the CANopen controller
// loop of flexarm-ctl and of flexarm-sim --transport canopen): builds the per-cycle
// Sample from what the control law saw and produced, and accumulates the Summary metrics
// (peak / RMS deflection, det A sign changes, neighbourhood intervals, peak torque and
// torque rate, tip errors, ...). Deterministic: the same inputs give bit-identical output.
#pragma once

#include <string>

#include "flexarm/fw/control_law.hpp"
#include "flexarm/sim/config.hpp"
#include "flexarm/sim/run.hpp"

namespace flexarm::sim {

class RunRecorder {
 public:
  /// Summary header (scenario, profile, strategy, durations, parameters) from cfg; plant
  /// and transport are the names shown in summary.json. Keeps the samples when
  /// cfg.record_timeseries.
  RunRecorder(const SimConfig& cfg, std::string plant, std::string transport);

  /// The controller state right after fw::control_init (path start and end).
  void begin(const fw::ControllerState<double>& st);
  /// One control cycle at control-law time t_s: measurement given to the law, its output,
  /// the controller state after the step, and the torque the plant receives this period.
  /// Returns the sample (also kept when recording the time series).
  const Sample& record(double t_s, const fw::Measurement<double>& meas, const fw::ControlOutput<double>& out,
                       const fw::ControllerState<double>& st, const Joint3& tau_applied_Nm);
  /// The run ended on a fault (controller or plant) at time t_s.
  void set_fault(std::string message, double t_s);
  /// Final metrics; st is the controller state at the end (re-planned motion end).
  /// Moves the result out: call once.
  RunResult finish(const fw::ControllerState<double>& st, double wall_s);

  [[nodiscard]] const Summary& summary() const { return r_.summary; }
  [[nodiscard]] const Sample& last() const { return last_; }
  [[nodiscard]] std::int64_t cycles() const { return r_.summary.cycles; }
  /// The last commanded torque of a non-fault cycle (zero before the first): what a drive
  /// with one period of actuation delay applies during the next period.
  [[nodiscard]] const Joint3& last_commanded() const { return prev_tau_; }

 private:
  const SimConfig& cfg_;
  RunResult r_;
  fw::Vec2<double> path_end_ = fw::Vec2<double>::Zero();
  double path_y_ = 0.0;
  double sum_sq_ = 0.0;
  int prev_sign_ = 0;
  Joint3 prev_tau_{};
  bool have_prev_tau_ = false;
  fw::Mode prev_mode_ = fw::Mode::kVibrationSuppression;
  Sample last_{};
};

}  // namespace flexarm::sim
