// Monte Carlo robustness runs (see montecarlo.hpp).
#include "flexarm/sim/montecarlo.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <istream>
#include <map>
#include <mutex>
#include <ostream>
#include <random>
#include <sstream>

#include "flexarm/sim/run.hpp"
#include "flexarm/sim/sweep.hpp"

namespace flexarm::sim {
namespace {

constexpr const char* kCsvHeader =
    "draw,seed,f_base_mass,f_m1,f_m3,f_m5,f_m2,f_m4,f_m6,f_I1,f_I2,f_I3,f_kb,f_db,crossed_cleanly,"
    "det_a_sign_changes,peak_deflection_m,fault";

/// Uniform in [1 - spread, 1 + spread] from 53 random bits (portable, unlike
/// std::uniform_real_distribution).
double factor(std::mt19937_64& eng, double spread) {
  const double u = static_cast<double>(eng() >> 11U) * 0x1.0p-53;
  return 1.0 + spread * (2.0 * u - 1.0);
}

std::size_t parse_size(std::string_view t, std::string_view what) {
  std::size_t v = 0;
  const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || p != t.data() + t.size()) {
    throw ConfigError(std::string(what) + ": '" + std::string(t) + "' is not a non-negative integer");
  }
  return v;
}

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  return out;
}

double parse_double(const std::string& t, const std::string& origin) {
  double v = 0.0;
  const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  if (t.empty() || ec != std::errc() || p != t.data() + t.size())
    throw ConfigError(origin + ": '" + t + "' is not a number");
  return v;
}

/// Nearest-rank percentile of sorted values (p in (0, 100]).
double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return std::nan("");
  const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size(), std::max<std::size_t>(rank, 1)) - 1];
}

}  // namespace

void parse_shard(std::string_view text, std::size_t& k, std::size_t& n) {
  const std::size_t slash = text.find('/');
  if (slash == std::string_view::npos) throw ConfigError("--shard: '" + std::string(text) + "' must be K/N");
  k = parse_size(text.substr(0, slash), "--shard K");
  n = parse_size(text.substr(slash + 1), "--shard N");
  if (n < 1 || k < 1 || k > n) throw ConfigError("--shard: '" + std::string(text) + "' needs 1 <= K <= N");
}

std::uint64_t mc_draw_seed(std::uint64_t base_seed, std::size_t draw) {
  // splitmix64 (Steele, Lea, Flood 2014): distinct, well-mixed seeds for consecutive draws.
  std::uint64_t z = base_seed + 0x9E3779B97F4A7C15ULL * (static_cast<std::uint64_t>(draw) + 1U);
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31U);
}

McFactors mc_factors(std::uint64_t draw_seed) {
  std::mt19937_64 eng(draw_seed);
  McFactors f;
  f.base_mass = factor(eng, kMcMassSpread);
  for (double& v : f.rod_mass) v = factor(eng, kMcMassSpread);
  for (double& v : f.distal_mass) v = factor(eng, kMcMassSpread);
  for (double& v : f.inertia) v = factor(eng, kMcMassSpread);
  f.base_stiffness = factor(eng, kMcStiffnessSpread);
  f.base_damping = factor(eng, kMcStiffnessSpread);
  return f;
}

fw::ArmParams<double> mc_plant_arm(const fw::ArmParams<double>& nominal, const McFactors& f) {
  fw::ArmParams<double> a = nominal;
  a.base_mass_kg = nominal.base_mass_kg * f.base_mass;
  a.base_stiffness_N_m = nominal.base_stiffness_N_m * f.base_stiffness;
  a.base_damping_Ns_m = nominal.base_damping_Ns_m * f.base_damping;
  for (std::size_t j = 0; j < 3; ++j) {
    a.rod_mass_kg[j] = nominal.rod_mass_kg[j] * f.rod_mass[j];
    a.distal_mass_kg[j] = nominal.distal_mass_kg[j] * f.distal_mass[j];
    a.inertia_about_joint_kgm2[j] = nominal.inertia_about_joint_kgm2[j] * f.inertia[j];
  }
  return a;
}

SimConfig mc_config(const SimConfig& base, std::uint64_t draw_seed, double noise_lsb) {
  SimConfig cfg = base;
  cfg.record_timeseries = false;
  cfg.plant = PlantKind::kModel;
  cfg.plant_arm = mc_plant_arm(base.arm, mc_factors(draw_seed));
  cfg.sensor.enabled = true;
  cfg.sensor.noise_lsb = noise_lsb;
  cfg.sensor.seed = mc_draw_seed(draw_seed, 0);  // a stream of its own
  return cfg;
}

std::vector<McRow> run_montecarlo(const SimConfig& base, const McOptions& opt) {
  std::vector<McRow> rows;
  for (std::size_t i = 0; i < opt.draws; ++i) {
    if (opt.single_draw >= 0 && i != static_cast<std::size_t>(opt.single_draw)) continue;
    if (i % opt.shard_n != opt.shard_k - 1) continue;
    McRow r;
    r.draw = i;
    r.seed = mc_draw_seed(opt.seed, i);
    r.f = mc_factors(r.seed);
    rows.push_back(r);
  }
  std::mutex mu;
  run_parallel(rows.size(), opt.workers, opt.progress, [&](std::size_t j) {
    McRow& row = rows[j];
    SimConfig cfg = mc_config(base, row.seed, opt.noise_lsb);
    cfg.scenario_name = base.scenario_name + "-draw" + std::to_string(row.draw);
    const RunResult r = run_scenario(cfg);
    std::lock_guard<std::mutex> lock(mu);
    row.crossed_cleanly = r.ok() && r.summary.crossed_cleanly();
    row.det_a_sign_changes = r.summary.det_a_sign_changes;
    row.peak_base_deflection_m = r.summary.peak_base_deflection_m;
    row.fault = r.ok() ? r.summary.fault.value_or("") : r.error;
  });
  return rows;
}

void write_mc_csv(std::ostream& os, const std::vector<McRow>& rows) {
  os << kCsvHeader << '\n';
  for (const McRow& r : rows) {
    std::string fault = r.fault;  // quoted field: no '"' inside
    std::replace(fault.begin(), fault.end(), '"', '\'');
    char buf[1024];
    const McFactors& f = r.f;
    std::snprintf(
        buf, sizeof buf,
        "%zu,%llu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%d,%.17g,\"%s\"\n", r.draw,
        static_cast<unsigned long long>(r.seed), f.base_mass, f.rod_mass[0], f.rod_mass[1], f.rod_mass[2],
        f.distal_mass[0], f.distal_mass[1], f.distal_mass[2], f.inertia[0], f.inertia[1], f.inertia[2],
        f.base_stiffness, f.base_damping, r.crossed_cleanly ? 1 : 0, r.det_a_sign_changes, r.peak_base_deflection_m,
        fault.c_str());
    os << buf;
  }
}

std::vector<McRow> read_mc_csv(std::istream& is, const std::string& origin, std::vector<std::string>* lines) {
  std::string line;
  if (!std::getline(is, line) || line != kCsvHeader) throw ConfigError(origin + ": not a montecarlo.csv (header)");
  std::vector<McRow> rows;
  std::size_t no = 1;
  while (std::getline(is, line)) {
    ++no;
    const std::string where = origin + ":" + std::to_string(no);
    const std::vector<std::string> c = split_csv_line(line);
    if (c.size() != 18) throw ConfigError(where + ": expected 18 fields, got " + std::to_string(c.size()));
    McRow r;
    r.draw = parse_size(c[0], where);
    r.seed = parse_size(c[1], where);
    double* fs[] = {&r.f.base_mass,      &r.f.rod_mass[0],    &r.f.rod_mass[1],    &r.f.rod_mass[2],
                    &r.f.distal_mass[0], &r.f.distal_mass[1], &r.f.distal_mass[2], &r.f.inertia[0],
                    &r.f.inertia[1],     &r.f.inertia[2],     &r.f.base_stiffness, &r.f.base_damping};
    for (std::size_t i = 0; i < 12; ++i) *fs[i] = parse_double(c[2 + i], where);
    r.crossed_cleanly = parse_size(c[14], where) != 0;
    r.det_a_sign_changes = static_cast<int>(parse_size(c[15], where));
    r.peak_base_deflection_m = parse_double(c[16], where);
    r.fault = c[17];
    rows.push_back(r);
    if (lines != nullptr) lines->push_back(line);
  }
  return rows;
}

void write_mc_markdown(std::ostream& os, const std::vector<McRow>& rows, const std::string& title) {
  std::size_t clean = 0;
  std::vector<double> peaks;
  std::map<std::string, std::size_t> faults;
  for (const McRow& r : rows) {
    clean += r.crossed_cleanly ? 1U : 0U;
    peaks.push_back(r.peak_base_deflection_m);
    if (!r.fault.empty()) ++faults[r.fault];
  }
  std::sort(peaks.begin(), peaks.end());
  os << "# flexarm-sim Monte Carlo: " << title << "\n\n";
  os << "Plant: the rigid model with m_b, m1..m6, I1..I3 drawn +-" << kMcMassSpread * 100 << " % and k_b, d_b +-"
     << kMcStiffnessSpread * 100
     << " % (uniform) around Table I; the controller keeps Table I. Sensors: q, qdot, x_b with Gaussian noise "
        "and quantised at the CAN LSBs. Clean: det A changed sign exactly once and no fault.\n\n";
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "| draws | crossed cleanly | share | peak defl. p50 [m] | p95 [m] | max [m] | faults |\n"
                "|---:|---:|---:|---:|---:|---:|---:|\n| %zu | %zu | %.3f | %.3e | %.3e | %.3e | %zu |\n",
                rows.size(), clean, rows.empty() ? 0.0 : static_cast<double>(clean) / static_cast<double>(rows.size()),
                percentile(peaks, 50), percentile(peaks, 95), peaks.empty() ? std::nan("") : peaks.back(),
                rows.size() - static_cast<std::size_t>(std::count_if(rows.begin(), rows.end(),
                                                                     [](const McRow& r) { return r.fault.empty(); })));
  os << buf;
  if (!faults.empty()) {
    os << "\nFaults:\n";
    for (const auto& [msg, n] : faults) os << "- " << msg << ": " << n << "\n";
  }
  std::vector<std::size_t> unclean;
  for (const McRow& r : rows) {
    if (!r.crossed_cleanly && unclean.size() < 20) unclean.push_back(r.draw);
  }
  if (!unclean.empty()) {
    os << "\nNot clean (first " << unclean.size() << "; rerun one with --draw I):";
    for (std::size_t d : unclean) os << ' ' << d;
    os << '\n';
  }
}

std::vector<McRow> merge_montecarlo(const std::vector<std::string>& shard_dirs, std::string& csv_text) {
  std::map<std::size_t, std::pair<McRow, std::string>> by_draw;
  for (const std::string& dir : shard_dirs) {
    const std::string path = dir + "/montecarlo.csv";
    std::ifstream in(path);
    if (!in) throw ConfigError(path + ": cannot be read");
    std::vector<std::string> lines;
    const std::vector<McRow> rows = read_mc_csv(in, path, &lines);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (!by_draw.emplace(rows[i].draw, std::make_pair(rows[i], lines[i])).second) {
        throw ConfigError(path + ": draw " + std::to_string(rows[i].draw) + " is in more than one shard");
      }
    }
  }
  std::vector<McRow> rows;
  std::ostringstream os;
  os << kCsvHeader << '\n';
  for (const auto& [draw, rl] : by_draw) {
    rows.push_back(rl.first);
    os << rl.second << '\n';
  }
  csv_text = os.str();
  return rows;
}

}  // namespace flexarm::sim
