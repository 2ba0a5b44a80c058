// Open-loop replay of a recorded closed-loop run through the controller in another scalar
// family, for the fixed-point sizing and accuracy figures of docs/fixed-point.md:
//   - replay_accuracy<S>: every recorded state (the double run's measurement) goes through
//     control_step<double> and control_step<S>; the torques are compared. With
//     sync_state, S's controller state is overwritten with the double controller's before
//     each step, so the difference is the arithmetic of one step alone; without, S's law
//     keeps its own state (mode, plans), as it would on the board.
//   - measure_ranges: the same replay in the instrumented family (Ranged, ranged.hpp)
//     records every named quantity's range.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "flexarm/sim/config.hpp"
#include "flexarm/sim/run.hpp"

namespace flexarm::sim {

struct ReplayAccuracy {
  std::string run;
  bool sync_state = true;
  long steps = 0;
  long far_steps = 0;        ///< steps with |det A| > far_det_a
  long far_within_lsb = 0;   ///< ... whose torques all agree within one CAN LSB
  double max_far_Nm = 0.0;   ///< max |tau_S - tau_double| over the far steps
  double max_near_Nm = 0.0;  ///< ... over the steps near the fold
  long mode_mismatches = 0;
  std::optional<std::string> fault;  ///< S's controller faulted (fault message, time)
  [[nodiscard]] double far_fraction() const {
    return far_steps > 0 ? static_cast<double>(far_within_lsb) / static_cast<double>(far_steps) : 1.0;
  }
};

inline constexpr double kFarDetA = 2e-5;  ///< |det A| beyond which a step is "away from the fold"

/// Fixed point (fw::FixedPoint) against double over a recorded run (cfg: the run's
/// configuration; samples: its timeseries, record_timeseries = true).
ReplayAccuracy replay_accuracy_fixed(const SimConfig& cfg, const std::vector<Sample>& samples, bool sync_state,
                                     const std::string& name);

/// One row of the range table.
struct RangeRow {
  std::string name;
  std::string unit;
  int fixed_exp = 0;
  double max_abs = 0.0;
  double min_abs_nonzero = 0.0;
  double p01_abs = 0.0;  ///< 1st-percentile magnitude of the nonzero values
  unsigned long count = 0;
  [[nodiscard]] double range() const;     ///< 2^(31 + exp)
  [[nodiscard]] double lsb() const;       ///< 2^exp
  [[nodiscard]] double headroom() const;  ///< range / max_abs
  [[nodiscard]] bool exempt() const;      ///< clamped by design (InvDetA)
};

/// Replays every run in the instrumented family (one pass per run; ranges accumulate)
/// and returns the rows sorted as the tags are declared.
std::vector<RangeRow> measure_ranges(const std::vector<std::pair<SimConfig, std::vector<Sample>>>& runs);

/// The runs the table is made from: the four runs of Sec. IV.C (fig3, fig4, fig6, fig7-com)
/// and the path-length sweep (lengths_mm x durations_s, momentum strategy), each run
/// closed loop in double with its timeseries recorded. Throws ConfigError.
std::vector<std::pair<SimConfig, std::vector<Sample>>> sizing_runs(const std::vector<double>& lengths_mm,
                                                                   const std::vector<double>& durations_s,
                                                                   std::vector<std::string>* names = nullptr);

}  // namespace flexarm::sim
