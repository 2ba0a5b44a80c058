// One recorder for every closed-loop run (flexarm-sim's run loop, the CANopen controller
// loop of flexarm-ctl and of flexarm-sim --transport canopen): builds the per-cycle
// Sample from what the control law saw and produced, and accumulates the Summary metrics
// (peak / RMS deflection, det A sign changes, neighbourhood intervals, peak torque and
// torque rate, tip errors, ...). Deterministic: the same inputs give bit-identical output.
#pragma once

#include <cstdint>
#include <string>

#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/scalar.hpp"
#include "flexarm/sim/config.hpp"
#include "flexarm/sim/run.hpp"
#include "flexarm/sim/scalar_convert.hpp"

namespace flexarm::sim {

class RunRecorder {
 public:
  /// Summary header (scenario, profile, strategy, durations, parameters) from cfg; plant
  /// and transport are the names shown in summary.json. Keeps the samples when
  /// cfg.record_timeseries.
  RunRecorder(const SimConfig& cfg, std::string plant, std::string transport);

  // The controller's values arrive in its scalar S and are recorded as double
  // (fw::to_double; S = double: unchanged).
  /// The controller state right after fw::control_init (path start and end).
  template <class S> void begin(const fw::ControllerState<S>& st) {
    begin_path(vec_to_double(st.path.start_m), fw::to_double(st.path.length_m), vec_to_double(st.path.direction));
  }
  /// One control cycle at control-law time t_s: measurement given to the law, its output,
  /// the controller state after the step, and the torque the plant receives this period.
  /// Returns the sample (also kept when recording the time series).
  template <class S>
  const Sample& record(double t_s, const fw::Measurement<S>& meas, const fw::ControlOutput<S>& out,
                       const fw::ControllerState<S>& st, const Joint3& tau_applied_Nm) {
    return record_double(t_s, measurement_to_double(meas), output_to_double(out), st.flags, tau_applied_Nm);
  }
  /// The run ended on a fault (controller or plant) at time t_s.
  void set_fault(std::string message, double t_s);
  /// Final metrics; st is the controller state at the end (re-planned motion end).
  /// Moves the result out: call once.
  template <class S> RunResult finish(const fw::ControllerState<S>& st, double wall_s) {
    return finish_double(fw::to_double(st.plan.t0_s) + fw::to_double(st.plan.duration_s), wall_s);
  }

  [[nodiscard]] const Summary& summary() const { return r_.summary; }
  [[nodiscard]] const Sample& last() const { return last_; }
  [[nodiscard]] std::int64_t cycles() const { return r_.summary.cycles; }
  /// The last commanded torque of a non-fault cycle (zero before the first): what a drive
  /// with one period of actuation delay applies during the next period.
  [[nodiscard]] const Joint3& last_commanded() const { return prev_tau_; }

 private:
  void begin_path(const fw::Vec2<double>& start_m, double length_m, const fw::Vec2<double>& direction);
  const Sample& record_double(double t_s, const fw::Measurement<double>& meas, const fw::ControlOutput<double>& out,
                              std::uint32_t flags, const Joint3& tau_applied_Nm);
  RunResult finish_double(double motion_end_s, double wall_s);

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
