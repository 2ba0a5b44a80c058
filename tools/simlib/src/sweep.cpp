// Sweep over path lengths and durations (see sweep.hpp).
#include "flexarm/sim/sweep.hpp"
#include "flexarm/sim/recorder.hpp"

#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <mutex>
#include <string>
#include <thread>

namespace flexarm::sim {
namespace {

double parse_number(std::string_view tok, std::string_view option) {
  while (!tok.empty() && tok.front() == ' ') tok.remove_prefix(1);
  while (!tok.empty() && tok.back() == ' ') tok.remove_suffix(1);
  double v = 0.0;
  const auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (tok.empty() || ec != std::errc() || p != tok.data() + tok.size() || !std::isfinite(v)) {
    throw ConfigError(std::string(option) + ": '" + std::string(tok) + "' is not a number");
  }
  return v;
}

void progress_bar(std::size_t done, std::size_t total) {
  constexpr std::size_t kWidth = 40;
  const std::size_t filled = total == 0 ? kWidth : done * kWidth / total;
  std::string bar(filled, '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r[%s] %zu/%zu runs", bar.c_str(), done, total);
  if (done == total) std::fputc('\n', stderr);
  std::fflush(stderr);
}

std::string fault_text(const Summary& s) { return s.fault ? *s.fault : std::string(); }

}  // namespace

double SweepRow::ratio() const {
  if (baseline.peak_base_deflection_m == 0.0) return std::numeric_limits<double>::quiet_NaN();
  return test.peak_base_deflection_m / baseline.peak_base_deflection_m;
}

std::vector<double> parse_value_list(std::string_view text, std::string_view option) {
  std::vector<double> out;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find(',', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view item = text.substr(pos, end - pos);
    const std::size_t c1 = item.find(':');
    if (c1 == std::string_view::npos) {
      out.push_back(parse_number(item, option));
    } else {
      const std::size_t c2 = item.find(':', c1 + 1);
      if (c2 == std::string_view::npos) {
        throw ConfigError(std::string(option) + ": range '" + std::string(item) + "' must be start:step:stop");
      }
      const double a = parse_number(item.substr(0, c1), option);
      const double step = parse_number(item.substr(c1 + 1, c2 - c1 - 1), option);
      const double b = parse_number(item.substr(c2 + 1), option);
      if (!(step > 0.0) || b < a) {
        throw ConfigError(std::string(option) + ": range '" + std::string(item) + "' needs step > 0 and stop >= start");
      }
      const double n = std::floor((b - a) / step + 1e-9);
      if (n > 10000.0)
        throw ConfigError(std::string(option) + ": range '" + std::string(item) + "' has too many values");
      for (long i = 0; i <= static_cast<long>(n); ++i) {
        // 12 significant digits: 0.016 + 2 * 0.012 is 0.04, not 0.040000000000000001.
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.12g", a + static_cast<double>(i) * step);
        out.push_back(std::strtod(buf, nullptr));
      }
    }
    pos = end + 1;
  }
  if (out.empty()) throw ConfigError(std::string(option) + ": no values");
  return out;
}

void run_parallel(std::size_t total, unsigned workers, bool progress, const std::function<void(std::size_t)>& job) {
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  std::mutex mu;
  if (progress) progress_bar(0, total);
  auto worker = [&]() {
    for (;;) {
      const std::size_t j = next.fetch_add(1);
      if (j >= total) return;
      job(j);
      std::lock_guard<std::mutex> lock(mu);
      ++done;
      if (progress) progress_bar(done, total);
    }
  };
  const unsigned n = std::max(1U, workers);
  std::vector<std::thread> pool;
  for (unsigned i = 1; i < n; ++i) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
}

std::vector<SweepRow> run_sweep(const SimConfig& base, const SweepOptions& opt) {
  std::vector<SweepRow> rows;
  for (double d : opt.durations_s) {
    for (double l : opt.lengths_m) {
      SweepRow r;
      r.length_m = l;
      r.duration_s = d;
      rows.push_back(r);
    }
  }
  const bool same = opt.strategy == fw::Strategy::kVibrationSuppressionOff;
  const std::size_t per_row = same ? 1 : 2;
  std::mutex mu;
  run_parallel(rows.size() * per_row, opt.workers, opt.progress, [&](std::size_t job) {
    SweepRow& row = rows[job / per_row];
    const bool baseline = (job % per_row) == 1;
    SimConfig cfg = base;
    cfg.record_timeseries = false;
    cfg.scenario.path_length_m = row.length_m;
    cfg.scenario.duration_s = row.duration_s;
    cfg.scenario.strategy = baseline ? fw::Strategy::kVibrationSuppressionOff : opt.strategy;
    if (baseline) {  // the vs_off comparison never runs a fold plan
      cfg.fold_planner = false;
      cfg.scenario.fold_plan = {};
    }
    char name[96];
    std::snprintf(name, sizeof name, "sweep-L%g-T%g", row.length_m, row.duration_s);
    cfg.scenario_name = name;
    RunResult r = run_scenario(cfg);
    if (!r.ok()) {
      r.summary.fault = r.error;
    }
    std::lock_guard<std::mutex> lock(mu);
    (baseline ? row.baseline : row.test) = r.summary;
    if (same) row.baseline = r.summary;
  });
  return rows;
}

void write_sweep_csv(std::ostream& os, const std::vector<SweepRow>& rows) {
  os << "length_m,duration_s,crossed_cleanly,det_a_sign_changes,fault,peak_deflection_test_m,"
        "peak_deflection_vs_off_m,ratio,vs_off_fault\n";
  char buf[512];
  for (const SweepRow& r : rows) {
    std::snprintf(buf, sizeof buf, "%.6g,%.6g,%d,%d,\"%s\",%.9g,%.9g,%.6g,\"%s\"\n", r.length_m, r.duration_s,
                  r.test.crossed_cleanly() ? 1 : 0, r.test.det_a_sign_changes, fault_text(r.test).c_str(),
                  r.test.peak_base_deflection_m, r.baseline.peak_base_deflection_m, r.ratio(),
                  fault_text(r.baseline).c_str());
    os << buf;
  }
}

namespace {

/// "1,1" (sign changes inside each neighbourhood), "-" without one.
std::string per_neighbourhood_text(const Summary& s) {
  std::string t;
  for (const Interval& iv : s.neighbourhood) {
    if (!t.empty()) t += ',';
    t += std::to_string(iv.sign_changes);
  }
  return t.empty() ? "-" : t;
}

std::string gains_text(const Summary& s) {
  const std::string t = fold_gains_text(s);
  return t.empty() ? "no plan" : t;
}

/// The fold planner's table (docs/results.md): per-neighbourhood crossings and the
/// issue's goal (every fold crossed cleanly, no fault, ratio <= 0.5).
void write_fold_sweep_markdown(std::ostream& os, const std::vector<SweepRow>& rows, const SimConfig& base) {
  os << "Fold planner, profile " << profile_name(base.profile) << ", plant " << plant_name(base.plant)
     << " (planning on the controller's own model), transport " << transport_name(base.transport.kind) << ", hold "
     << base.hold_s
     << " s. Every fold crossed cleanly: no fault, one det A sign change inside each "
        "neighbourhood, none outside. Goal: that and ratio <= 0.5.\n\n";
  os << "| length [m] | duration [s] | goal met | every fold crossed cleanly | plan c_k (then c after) | "
        "sign changes per neighbourhood | sign changes outside | fault | peak deflection fold-planner [m] | "
        "peak deflection vs_off [m] | ratio | vs_off fault |\n";
  os << "|---:|---:|:---:|:---:|---|---|---:|---|---:|---:|---:|---|\n";
  char buf[768];
  for (const SweepRow& r : rows) {
    const bool clean = r.test.crossed_every_fold_cleanly();
    const bool goal = clean && r.ratio() <= 0.5;
    std::snprintf(buf, sizeof buf, "| %.4g | %.4g | %s | %s | %s | %s | %d | %s | %.3e | %.3e | %.3g | %s |\n",
                  r.length_m, r.duration_s, goal ? "yes" : "no", clean ? "yes" : "no", gains_text(r.test).c_str(),
                  per_neighbourhood_text(r.test).c_str(), r.test.sign_changes_outside,
                  r.test.fault ? r.test.fault->c_str() : "-", r.test.peak_base_deflection_m,
                  r.baseline.peak_base_deflection_m, r.ratio(), r.baseline.fault ? r.baseline.fault->c_str() : "-");
    os << buf;
  }
}

}  // namespace

void write_sweep_markdown(std::ostream& os, const std::vector<SweepRow>& rows, const SimConfig& base,
                          const SweepOptions& opt) {
  if (base.fold_planner) {
    write_fold_sweep_markdown(os, rows, base);
    return;
  }
  os << "# flexarm-sim sweep: strategy " << strategy_name(opt.strategy) << " vs vs_off\n\n";
  os << "Profile " << profile_name(base.profile) << ", plant " << plant_name(base.plant) << ", transport "
     << transport_name(base.transport.kind);
  // The default scalar (double) is not named, so a double sweep's table is unchanged.
  if (base.scalar != ScalarKind::kDouble) os << ", controller scalar " << scalar_name(base.scalar);
  os << ", hold " << base.hold_s << " s. "
     << "Crossed cleanly: det A changed sign exactly once and no fault.\n\n";
  os << "| length [m] | duration [s] | crossed cleanly | det A sign changes | fault | peak deflection "
     << strategy_name(opt.strategy) << " [m] | peak deflection vs_off [m] | ratio | vs_off fault |\n";
  os << "|---:|---:|:---:|---:|---|---:|---:|---:|---|\n";
  char buf[512];
  for (const SweepRow& r : rows) {
    std::snprintf(buf, sizeof buf, "| %.4g | %.4g | %s | %d | %s | %.3e | %.3e | %.3g | %s |\n", r.length_m,
                  r.duration_s, r.test.crossed_cleanly() ? "yes" : "no", r.test.det_a_sign_changes,
                  r.test.fault ? r.test.fault->c_str() : "-", r.test.peak_base_deflection_m,
                  r.baseline.peak_base_deflection_m, r.ratio(), r.baseline.fault ? r.baseline.fault->c_str() : "-");
    os << buf;
  }
}

}  // namespace flexarm::sim
