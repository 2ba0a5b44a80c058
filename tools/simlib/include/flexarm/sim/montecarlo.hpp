// Monte Carlo robustness runs (flexarm-sim sweep --monte-carlo N): the plant's parameters
// drawn around Table I while the controller keeps the nominal model, sensor noise and
// quantisation at the CAN resolutions, one seed per draw so every draw reruns alone, and
// sharding (--shard K/N) with a merge that gives the unsharded result bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "flexarm/fw/params.hpp"
#include "flexarm/sim/config.hpp"

namespace flexarm::sim {

/// Relative half-widths of the uniform draws (the issue: masses and inertias +-10 %,
/// k_b and d_b +-20 %).
inline constexpr double kMcMassSpread = 0.10;
inline constexpr double kMcStiffnessSpread = 0.20;
/// Largest draw count of one run (each draw is one closed-loop run).
inline constexpr std::size_t kMaxMcDraws = 1000000;

/// The factors of one draw on the Table I values, in the CSV's column order.
struct McFactors {
  double base_mass = 1.0;
  double rod_mass[3] = {1.0, 1.0, 1.0};     ///< m1, m3, m5
  double distal_mass[3] = {1.0, 1.0, 1.0};  ///< m2, m4, m6
  double inertia[3] = {1.0, 1.0, 1.0};      ///< I1..I3 (about the joints)
  double base_stiffness = 1.0;              ///< k_b
  double base_damping = 1.0;                ///< d_b
};

struct McRow {
  std::size_t draw = 0;
  std::uint64_t seed = 0;  ///< this draw's seed (factors and sensor noise)
  McFactors f;
  bool crossed_cleanly = false;
  int det_a_sign_changes = 0;
  double peak_base_deflection_m = 0.0;
  std::string fault;  ///< empty: none
};

struct McOptions {
  std::size_t draws = 0;
  std::uint64_t seed = 1;
  std::size_t shard_k = 1;  ///< 1-based: this shard runs the draws i with i % shard_n == shard_k - 1
  std::size_t shard_n = 1;
  long single_draw = -1;   ///< >= 0: only this draw (a rerun of one draw)
  double noise_lsb = 1.0;  ///< sensor noise, in CAN LSBs (0: quantisation only)
  unsigned workers = 2;
  bool progress = true;
};

/// "K/N" with 1 <= K <= N. Throws ConfigError.
void parse_shard(std::string_view text, std::size_t& k, std::size_t& n);
/// Seed of draw i of base seed s (splitmix64 of s + i).
std::uint64_t mc_draw_seed(std::uint64_t base_seed, std::size_t draw);
/// The factors of a draw seed (uniform, portable: 53-bit mantissas of mt19937_64).
McFactors mc_factors(std::uint64_t draw_seed);
/// Table I scaled by the factors.
fw::ArmParams<double> mc_plant_arm(const fw::ArmParams<double>& nominal, const McFactors& f);
/// The configuration of one draw: the plant model with its own parameters, the sensor stage on.
SimConfig mc_config(const SimConfig& base, std::uint64_t draw_seed, double noise_lsb);

/// Runs the draws of this shard (in draw order in the result) on opt.workers threads.
std::vector<McRow> run_montecarlo(const SimConfig& base, const McOptions& opt);

/// montecarlo.csv: one row per draw; doubles in %.17g (exact round trip).
void write_mc_csv(std::ostream& os, const std::vector<McRow>& rows);
/// Parses a montecarlo.csv (throws ConfigError naming `origin` on a bad line). Each row's
/// text is kept in `lines` (in file order) when non-null.
std::vector<McRow> read_mc_csv(std::istream& is, const std::string& origin, std::vector<std::string>* lines = nullptr);
/// The report: share of clean crossings, peak deflection p50/p95/max, faults.
void write_mc_markdown(std::ostream& os, const std::vector<McRow>& rows, const std::string& title);

/// Merges shard directories (each with montecarlo.csv) into out_dir: the rows sorted by
/// draw, every draw at most once (a duplicate is an error), the same montecarlo.csv and
/// montecarlo.md as the unsharded run. Throws ConfigError; returns the merged rows.
std::vector<McRow> merge_montecarlo(const std::vector<std::string>& shard_dirs, std::string& csv_text);

}  // namespace flexarm::sim
