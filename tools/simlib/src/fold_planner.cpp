// The fold planner (see fold_planner.hpp).
#include "flexarm/sim/fold_planner.hpp"

#include <cstddef>

namespace flexarm::sim {

std::vector<double> FoldPlannerOptions::default_gains() {
  constexpr int kGains = 20;
  std::vector<double> g;
  g.reserve(kGains);
  for (int i = 0; i < kGains; ++i) g.push_back(0.05 * i);
  return g;
}

FoldVerdict judge_fold_run(const Summary& s, unsigned folds) {
  FoldVerdict v{};
  v.peak_deflection_m = s.peak_base_deflection_m;
  if (s.fault.has_value() || s.neighbourhood.size() != folds) return v;
  for (const Interval& iv : s.neighbourhood) {
    if (iv.sign_changes != 1 || iv.t_out_s < 0.0) return v;
  }
  // Outside a neighbourhood, det A may change sign only after the last planned exit:
  // that is the next fold, for the next planning step.
  if (s.sign_changes_outside != s.sign_changes_after_last_exit) return v;
  v.admissible = true;
  v.complete = s.sign_changes_outside == 0;
  return v;
}

namespace {

SimConfig planning_config(const SimConfig& cfg, const fw::FoldPlan<double>& plan) {
  SimConfig c = cfg;
  c.plant = PlantKind::kModel;
  c.transport = TransportConfig{};
  c.scalar = ScalarKind::kDouble;
  c.record_timeseries = false;
  c.timeseries_csv = nullptr;
  c.fold_planner = false;
  c.scenario.fold_plan = plan;
  return c;
}

}  // namespace

FoldPlanResult plan_folds(const SimConfig& cfg, const FoldPlannerOptions& opt) {
  FoldPlanResult res{};
  fw::FoldPlan<double> plan{};
  for (unsigned k = 0; k < fw::kMaxPlannedFolds; ++k) {
    bool found = false;
    bool failed = false;
    std::size_t best_i = 0;
    FoldVerdict best{};
    fw::FoldPlan<double> best_plan{};
    // Runs the plan with gain c for fold k; returns whether it is admissible and keeps
    // the best (is_best): a complete plan beats an incomplete one, then the lower peak
    // deflection.
    bool is_best = false;
    auto try_gain = [&](double c) {
      is_best = false;
      fw::FoldPlan<double> trial = plan;
      trial.folds = k + 1;
      trial.anticipation[k] = c;
      trial.anticipation[k + 1] = 0.0;
      const RunResult r = run_scenario(planning_config(cfg, trial));
      ++res.trials;
      if (!r.ok()) {
        failed = true;
        return false;
      }
      const FoldVerdict v = judge_fold_run(r.summary, k + 1);
      if (!v.admissible) return false;
      const bool better = !found || (v.complete && !best.complete) ||
                          (v.complete == best.complete && v.peak_deflection_m < best.peak_deflection_m);
      if (better) {
        found = true;
        best = v;
        best_plan = trial;
        is_best = true;
      }
      return true;
    };
    std::vector<bool> ok;
    for (std::size_t i = 0; i < opt.gains.size(); ++i) {
      ok.push_back(try_gain(opt.gains[i]));
      if (is_best) best_i = i;
    }
    if (failed || !found) return res;  // fold k cannot be entered and crossed: keep the plan of folds 0..k-1
    // Refine towards the upper edge of the admissible window: bisect between the best
    // gain and the next grid gain if that one was not admissible.
    if (best_i + 1 < opt.gains.size() && !ok[best_i + 1]) {
      double lo = opt.gains[best_i];
      double hi = opt.gains[best_i + 1];
      for (int b = 0; b < opt.refine_steps && !failed; ++b) {
        const double mid = 0.5 * (lo + hi);
        (try_gain(mid) ? lo : hi) = mid;
      }
    }
    if (failed) return res;
    plan = best_plan;
    res.plan = plan;
    res.model_peak_deflection_m = best.peak_deflection_m;
    if (best.complete) {
      res.complete = true;
      return res;
    }
  }
  return res;
}

SimConfig with_fold_plan(const SimConfig& cfg, FoldPlanResult* result) {
  if (!cfg.fold_planner || fw::fold_plan_active(cfg.scenario.fold_plan)) return cfg;
  const FoldPlanResult r = plan_folds(cfg);
  if (result != nullptr) *result = r;
  SimConfig c = cfg;
  c.scenario.fold_plan = r.plan;
  return c;
}

}  // namespace flexarm::sim
