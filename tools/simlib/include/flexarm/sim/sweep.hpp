// Sweep: every (path length, duration) combination with the strategy under test and the
// matching vs_off run, two worker threads, progress on stderr, Markdown + CSV table.
#pragma once

#include <cstddef>
#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "flexarm/sim/config.hpp"
#include "flexarm/sim/run.hpp"

namespace flexarm::sim {

struct SweepRow {
  double length_m = 0.0;
  double duration_s = 0.0;
  Summary test;          ///< strategy under test
  Summary baseline;      ///< vs_off
  double ratio() const;  ///< peak deflection test / baseline (NaN if baseline is 0)
};

/// "a,b,c" or "start:step:stop" (inclusive, to 1e-9 relative) or a mix "a,b:s:c".
/// Throws ConfigError naming the option.
std::vector<double> parse_value_list(std::string_view text, std::string_view option);

/// Largest sweep grid (lengths x durations) accepted: two runs per point, so 10000 points
/// are already hours of simulation; a larger grid is refused before anything is allocated.
inline constexpr std::size_t kMaxSweepPoints = 10000;

struct SweepOptions {
  std::vector<double> lengths_m;
  std::vector<double> durations_s;
  fw::Strategy strategy = fw::Strategy::kMomentumConservation;
  unsigned workers = 2;
  bool progress = true;  ///< progress bar on stderr
};

/// Runs job(0) .. job(total - 1) on `workers` threads (the calling thread is one of them),
/// with a progress bar "[###...] done/total runs" on stderr when progress is set. job must
/// be safe to call concurrently for different indices; the progress count is serialised.
void run_parallel(std::size_t total, unsigned workers, bool progress, const std::function<void(std::size_t)>& job);

/// Runs the sweep from the base configuration. Rows ordered by duration, then length.
std::vector<SweepRow> run_sweep(const SimConfig& base, const SweepOptions& opt);
void write_sweep_csv(std::ostream& os, const std::vector<SweepRow>& rows);
void write_sweep_markdown(std::ostream& os, const std::vector<SweepRow>& rows, const SimConfig& base,
                          const SweepOptions& opt);

}  // namespace flexarm::sim
