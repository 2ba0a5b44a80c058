// The fold planner (docs/interpretation.md 3.5): before the motion it simulates the path
// with the controller's own model (fw::control_step against the rigid-model plant, never
// MuJoCo), finds the folds the run meets and chooses one anticipation gain c_k per fold
// (fw::FoldPlan), fold after fold: for fold k it tries every candidate gain with the
// gains of folds 0..k-1 fixed, keeps those whose run enters neighbourhood k and crosses
// det A = 0 exactly once inside each neighbourhood and never outside one up to its exit,
// without fault, and takes the one with the lowest peak base deflection. It stops when a
// run crosses every fold cleanly, or when no candidate is admissible. The planning runs
// are the real run on the model plant: same path, controller, parameters and hold.
// Host code (double, heap): it runs on the host before the motion, like the choice of the
// path itself; the controller only reads the resulting fixed-size plan.
#pragma once

#include <string>
#include <vector>

#include "flexarm/fw/fold_plan.hpp"
#include "flexarm/sim/config.hpp"
#include "flexarm/sim/run.hpp"

namespace flexarm::sim {

struct FoldPlannerOptions {
  /// Candidate anticipation gains per fold: 0 (the paper) to 0.95 in steps of 0.05;
  /// c = 1 moves the CoM as motion without self-motion and avoids the folds
  /// (docs/results.md), so it is not a candidate.
  std::vector<double> gains = default_gains();
  /// Bisection steps between the best admissible gain and the next grid gain when that
  /// one is not admissible: within a fold's admissible window the peak deflection falls
  /// towards the window's upper edge (docs/interpretation.md 3.5).
  int refine_steps = 3;
  static std::vector<double> default_gains();
};

/// How a run met its folds (from its Summary's neighbourhood intervals).
struct FoldVerdict {
  bool admissible =
      false;  ///< no fault, every planned neighbourhood entered, each with one crossing, none outside before the last exit
  bool complete = false;  ///< admissible and no sign change after the last exit: every fold crossed cleanly
  double peak_deflection_m = 0.0;
};

/// Judges a planning run that planned `folds` folds. Pure.
FoldVerdict judge_fold_run(const Summary& s, unsigned folds);

struct FoldPlanResult {
  fw::FoldPlan<double> plan{};           ///< folds = 0 if no fold could be entered and crossed
  bool complete = false;                 ///< the model run with this plan crosses every fold cleanly
  int trials = 0;                        ///< planning runs
  double model_peak_deflection_m = 0.0;  ///< of the chosen plan's model run
};

/// Plans cfg's path (cfg.scenario: length, duration, q0; cfg.control). Deterministic.
FoldPlanResult plan_folds(const SimConfig& cfg, const FoldPlannerOptions& opt = {});

/// cfg with its fold plan filled in by plan_folds when cfg.fold_planner is set and no
/// plan is given (otherwise cfg unchanged). result, if given, receives the planner's result.
SimConfig with_fold_plan(const SimConfig& cfg, FoldPlanResult* result = nullptr);

}  // namespace flexarm::sim
