// Scenario/config loading: profiles, TOML files, --set overrides (see config.hpp).
#include "flexarm/sim/config.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <toml++/toml.h>
#include <type_traits>
#include <utility>
#include <vector>

#include "flexarm/fw/fixed_convert.hpp"
#include "flexarm/fw/params.hpp"

namespace flexarm::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// Shortest form that reads back as v: a value just outside a range is shown as it is
/// (1.0000004, not 1).
std::string fmt_num(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::string range_text(double lo, double hi, std::string_view unit) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "[%g, %g]", lo, hi);
  std::string r(buf);
  if (!unit.empty() && unit != "1") {
    r += ' ';
    r.append(unit);
  }
  return r;
}

std::string_view type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a floating-point number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    case toml::node_type::none: break;
  }
  return "nothing";
}

std::string value_text(const toml::node& n) {
  std::ostringstream os;
  n.visit([&os](auto&& v) { os << v; });
  return os.str();
}

[[noreturn]] void fail(const std::string& origin, const std::string& msg) {
  throw ConfigError(origin.empty() ? msg : origin + ": " + msg);
}

/// A number in [lo, hi]; integers are accepted for floating-point parameters.
double number_in_range(const toml::node& n, std::string_view name, double lo, double hi, std::string_view unit,
                       const std::string& origin) {
  if (!n.is_number()) {
    fail(origin, "parameter '" + std::string(name) + "' expects a number in " + range_text(lo, hi, unit) + ", got " +
                     std::string(type_name(n)) + " (" + value_text(n) + ")");
  }
  const double v = n.value<double>().value_or(std::nan(""));
  if (!std::isfinite(v) || v < lo || hi < v) {
    fail(origin,
         "parameter '" + std::string(name) + "' = " + fmt_num(v) + " is out of range " + range_text(lo, hi, unit));
  }
  if (unit == "count" && v != std::floor(v)) {
    fail(origin, "parameter '" + std::string(name) + "' = " + fmt_num(v) + " is a count: it must be an integer in " +
                     range_text(lo, hi, ""));
  }
  return v;
}

/// scenario.name names the default output directory (out/<name>-<profile>): one path
/// component, so it cannot point outside out/.
std::string checked_scenario_name(const std::string& name, const std::string& origin) {
  if (name.empty() || name.find_first_of("/\\") != std::string::npos || name.find("..") != std::string::npos ||
      name.find('\0') != std::string::npos) {
    fail(origin, "scenario name '" + name +
                     "' must be non-empty and contain no '/', '\\' or '..' "
                     "(it names the output directory)");
  }
  return name;
}

std::string string_value(const toml::node& n, std::string_view name, std::string_view allowed,
                         const std::string& origin) {
  if (!n.is_string()) {
    fail(origin, "parameter '" + std::string(name) + "' expects a string (" + std::string(allowed) + "), got " +
                     std::string(type_name(n)) + " (" + value_text(n) + ")");
  }
  return *n.value<std::string>();
}

/// "0 sampled (paper), 1 passage" -> {(0, "sampled"), (1, "passage")}.
std::vector<std::pair<int, std::string>> enum_names(std::string_view desc) {
  std::vector<std::pair<int, std::string>> out;
  std::size_t pos = 0;
  while (pos < desc.size()) {
    std::size_t end = desc.find(',', pos);
    if (end == std::string_view::npos) end = desc.size();
    std::string_view piece = desc.substr(pos, end - pos);
    while (!piece.empty() && piece.front() == ' ') piece.remove_prefix(1);
    int value = 0;
    const auto [p, ec] = std::from_chars(piece.data(), piece.data() + piece.size(), value);
    if (ec == std::errc()) {
      std::string_view rest = piece.substr(static_cast<std::size_t>(p - piece.data()));
      while (!rest.empty() && rest.front() == ' ') rest.remove_prefix(1);
      std::size_t n = 0;
      while (n < rest.size() && (std::isalnum(static_cast<unsigned char>(rest[n])) != 0 || rest[n] == '_')) ++n;
      if (n > 0) out.emplace_back(value, std::string(rest.substr(0, n)));
    }
    pos = end + 1;
  }
  return out;
}

int enum_value(const toml::node& n, std::string_view name, int lo, int hi, std::string_view desc,
               const std::string& origin) {
  const std::string allowed =
      "integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]: " + std::string(desc);
  if (n.is_string()) {
    const std::string s = *n.value<std::string>();
    for (const auto& [v, word] : enum_names(desc)) {
      if (word == s) return v;
    }
    fail(origin, "parameter '" + std::string(name) + "' = '" + s + "' is not one of: " + allowed);
  }
  if (!n.is_integer()) {
    fail(origin, "parameter '" + std::string(name) + "' expects an " + allowed + ", got " + std::string(type_name(n)) +
                     " (" + value_text(n) + ")");
  }
  const std::int64_t v = *n.value<std::int64_t>();
  if (v < lo || hi < v) {
    fail(origin, "parameter '" + std::string(name) + "' = " + std::to_string(v) + " is out of range [" +
                     std::to_string(lo) + ", " + std::to_string(hi) + "] (" + std::string(desc) + ")");
  }
  return static_cast<int>(v);
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0U : 1U)});
      diag = up;
    }
  }
  return row[b.size()];
}

// --- the settable names ----------------------------------------------------------------
struct ScenarioKey {
  const char* name;
  double lo;
  double hi;
  const char* unit;
};
// Ranges of the scenario keys (the firmware's ScenarioParams carry none).
constexpr ScenarioKey kPathLength{"path_length_m", 1e-4, 1.0, "m"};
constexpr ScenarioKey kDuration{"duration_s", 0.05, 1000.0, "s"};
constexpr ScenarioKey kHold{"hold_s", 0.0, 1000.0, "s"};
constexpr ScenarioKey kQ0{"q0_deg", -360.0, 360.0, "deg"};
constexpr ScenarioKey kFoldAnticipation{"fold_anticipation", 0.0, 10.0, "1"};  // the com_anticipation range
constexpr ScenarioKey kTorqueStep{"torque_step_Nm", 0.0, 1.0, "Nm"};
// 0.1 ms (the MuJoCo timestep) to 100 ms; a whole number of microseconds (0x1006).
constexpr ScenarioKey kControlPeriod{"control_period_s", 1e-4, 0.1, "s"};

std::vector<std::string> all_names() {
  std::vector<std::string> names;
  fw::ControlParams<double> p{};
  fw::visit_params(p, [&](const char* n, double&, double, double, const char*) { names.emplace_back(n); });
  fw::visit_enum_params(p, [&](const char* n, int&, int, int, const char*) { names.emplace_back(n); });
  for (const char* n :
       {"name", "strategy", "path_length_m", "duration_s", "hold_s", "q0_deg", "fold_anticipation", "fold_planner"}) {
    names.push_back(std::string("scenario.") + n);
  }
  for (const char* n : {"transport", "torque_step_Nm", "control_period_s", "plant", "scalar"})
    names.push_back(std::string("sim.") + n);
  return names;
}

[[noreturn]] void unknown(std::string_view full, const std::string& origin) {
  std::string msg = "unknown parameter '" + std::string(full) + "'";
  std::string best;
  std::size_t best_d = 4;
  for (const auto& n : all_names()) {
    const std::size_t d = std::min(edit_distance(full, n), edit_distance(full, "control." + n));
    if (d < best_d) {
      best_d = d;
      best = n;
    }
  }
  if (!best.empty()) msg += " (did you mean '" + best + "'?)";
  msg += "; flexarm-sim --list shows every name";
  fail(origin, msg);
}

void set_control(SimConfig& cfg, std::string_view key, const toml::node& n, const std::string& origin) {
  bool found = false;
  fw::visit_params(cfg.control, [&](const char* name, double& v, double lo, double hi, const char* unit) {
    if (key == name) {
      found = true;
      v = number_in_range(n, name, lo, hi, unit, origin);
    }
  });
  if (found) return;
  fw::visit_enum_params(cfg.control, [&](const char* name, int& v, int lo, int hi, const char* desc) {
    if (key == name) {
      found = true;
      v = enum_value(n, name, lo, hi, desc, origin);
    }
  });
  if (!found) unknown(key, origin);
}

/// A --set value "a,b,c" (a string) as the TOML array [a, b, c]; a clear error if it is not one.
toml::array array_of_set_text(const toml::node& n, const std::string& name, const std::string& want,
                              const std::string& origin) {
  toml::table t;
  try {
    t = toml::parse("v = [" + *n.value<std::string>() + "]");
  } catch (const toml::parse_error&) {
    fail(origin, "parameter '" + name + "' expects " + want + ", got '" + *n.value<std::string>() + "'");
  }
  const toml::array* a = t.get_as<toml::array>("v");
  return a != nullptr ? *a : toml::array{};
}

void set_q0(SimConfig& cfg, const toml::node& n, const std::string& origin) {
  const std::string name = "scenario.q0_deg";
  const std::string want = "an array of 3 numbers in " + range_text(kQ0.lo, kQ0.hi, kQ0.unit);
  if (n.is_string()) {  // --set scenario.q0_deg=0,20,20
    set_q0(cfg, array_of_set_text(n, name, want, origin), origin);
    return;
  }
  const toml::array* a = n.as_array();
  if (a == nullptr || a->size() != 3) {
    fail(origin, "parameter '" + name + "' expects " + want + ", got " + std::string(type_name(n)) + " (" +
                     value_text(n) + ")");
  }
  for (int i = 0; i < 3; ++i) {
    const double deg = number_in_range(*a->get(static_cast<std::size_t>(i)), name + "[" + std::to_string(i) + "]",
                                       kQ0.lo, kQ0.hi, kQ0.unit, origin);
    cfg.scenario.q0_rad[i] = deg * kPi / 180.0;
  }
}

/// scenario.fold_anticipation = [c_0, ..., c_{n-1}, c_after]: a fold plan of n folds
/// (fw::FoldPlan); [] clears it.
void set_fold_anticipation(SimConfig& cfg, const toml::node& n, const std::string& origin) {
  const std::string name = "scenario.fold_anticipation";
  const std::string want = "an array of 2 to " + std::to_string(fw::kMaxPlannedFolds + 1) + " numbers in " +
                           range_text(kFoldAnticipation.lo, kFoldAnticipation.hi, kFoldAnticipation.unit) +
                           " (one per fold, then the gain after the last), or []";
  if (n.is_string()) {  // --set scenario.fold_anticipation=0.3,0.5,0
    set_fold_anticipation(cfg, array_of_set_text(n, name, want, origin), origin);
    return;
  }
  const toml::array* a = n.as_array();
  if (a == nullptr || a->size() == 1 || a->size() > fw::kMaxPlannedFolds + 1) {
    fail(origin, "parameter '" + name + "' expects " + want + ", got " + std::string(type_name(n)) + " (" +
                     value_text(n) + ")");
  }
  fw::FoldPlan<double> plan{};
  for (std::size_t i = 0; i < a->size(); ++i) {
    plan.anticipation[i] = number_in_range(*a->get(i), name + "[" + std::to_string(i) + "]", kFoldAnticipation.lo,
                                           kFoldAnticipation.hi, kFoldAnticipation.unit, origin);
  }
  plan.folds = a->empty() ? 0U : static_cast<std::uint32_t>(a->size() - 1);
  cfg.scenario.fold_plan = plan;
}

void set_scenario(SimConfig& cfg, std::string_view key, const toml::node& n, const std::string& origin) {
  const std::string full = "scenario." + std::string(key);
  if (key == "name") {
    cfg.scenario_name = checked_scenario_name(string_value(n, full, "text without '/', '\\' or '..'", origin), origin);
  } else if (key == "strategy") {
    const std::string s = string_value(n, full, "vs_on, vs_off or momentum", origin);
    try {
      cfg.scenario.strategy = parse_strategy(s);
    } catch (const ConfigError& e) {
      fail(origin, "parameter '" + full + "': " + e.what());
    }
  } else if (key == kPathLength.name) {
    cfg.scenario.path_length_m = number_in_range(n, full, kPathLength.lo, kPathLength.hi, kPathLength.unit, origin);
  } else if (key == kDuration.name) {
    cfg.scenario.duration_s = number_in_range(n, full, kDuration.lo, kDuration.hi, kDuration.unit, origin);
  } else if (key == kHold.name) {
    cfg.hold_s = number_in_range(n, full, kHold.lo, kHold.hi, kHold.unit, origin);
  } else if (key == kQ0.name) {
    set_q0(cfg, n, origin);
  } else if (key == kFoldAnticipation.name) {
    set_fold_anticipation(cfg, n, origin);
  } else if (key == "fold_planner") {
    const toml::value<bool>* b = n.as_boolean();
    if (b == nullptr) fail(origin, "parameter '" + full + "' expects true or false, got " + value_text(n));
    cfg.fold_planner = b->get();
  } else {
    unknown(full, origin);
  }
}

void set_sim(SimConfig& cfg, std::string_view key, const toml::node& n, const std::string& origin) {
  const std::string full = "sim." + std::string(key);
  try {
    if (key == "transport") {
      cfg.transport.kind = parse_transport(string_value(n, full, "ideal, delayed-quantised or canopen", origin));
    } else if (key == kTorqueStep.name) {
      cfg.transport.torque_step_Nm = number_in_range(n, full, kTorqueStep.lo, kTorqueStep.hi, kTorqueStep.unit, origin);
    } else if (key == kControlPeriod.name) {
      const double T = number_in_range(n, full, kControlPeriod.lo, kControlPeriod.hi, kControlPeriod.unit, origin);
      const double us = T * 1e6;
      if (std::abs(us - std::round(us)) > 1e-6 * us) {
        throw ConfigError("must be a whole number of microseconds (0x1006), got " + std::to_string(T) + " s");
      }
      cfg.control_period_s = T;
    } else if (key == "plant") {
      cfg.plant = parse_plant(string_value(n, full, "mujoco or model", origin));
    } else if (key == "scalar") {
      cfg.scalar = parse_scalar(string_value(n, full, "double, float or fixed", origin));
    } else {
      unknown(full, origin);
    }
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    if (what.find("parameter '") != std::string::npos) throw;
    fail(origin, "parameter '" + full + "': " + what);
  }
}

/// name: "kd_x", "control.kd_x", "scenario.duration_s", "sim.transport".
void set_by_name(SimConfig& cfg, std::string_view name, const toml::node& n, const std::string& origin) {
  const std::size_t dot = name.find('.');
  if (dot == std::string_view::npos) {
    set_control(cfg, name, n, origin);
    return;
  }
  const std::string_view table = name.substr(0, dot);
  const std::string_view key = name.substr(dot + 1);
  if (table == "control") {
    set_control(cfg, key, n, origin);
  } else if (table == "scenario") {
    set_scenario(cfg, key, n, origin);
  } else if (table == "sim") {
    set_sim(cfg, key, n, origin);
  } else {
    unknown(name, origin);
  }
}

void apply_table(SimConfig& cfg, const toml::table& root, const std::string& origin) {
  // Check the whole file before changing anything, by applying to a copy.
  SimConfig tmp = cfg;
  for (auto&& [k, v] : root) {
    const std::string_view table = k.str();
    if (table == "description" && v.is_string()) continue;
    if (table != "scenario" && table != "control" && table != "sim") {
      fail(origin,
           "unknown table or key '" + std::string(table) + "' (expected [scenario], [control], [sim] or description)");
    }
    const toml::table* t = v.as_table();
    if (t == nullptr) fail(origin, "'" + std::string(table) + "' must be a table");
    for (auto&& [key, node] : *t) {
      set_by_name(tmp, std::string(table) + "." + std::string(key.str()), node,
                  origin + " [" + std::string(table) + "] " + std::string(key.str()));
    }
  }
  cfg = tmp;
}

}  // namespace

PlantKind SimConfig::default_plant() { return mujoco_available() ? PlantKind::kMujoco : PlantKind::kModel; }

SimConfig make_config(Profile profile) {
  SimConfig c{};
  c.profile = profile;
  c.control = profile == Profile::kPaper ? fw::paper_profile<double>() : fw::robust_profile<double>();
  return c;
}

Profile parse_profile(std::string_view name) {
  if (name == "robust") return Profile::kRobust;
  if (name == "paper") return Profile::kPaper;
  throw ConfigError("unknown profile '" + std::string(name) + "' (robust or paper)");
}
std::string_view profile_name(Profile p) { return p == Profile::kPaper ? "paper" : "robust"; }

fw::Strategy parse_strategy(std::string_view name) {
  if (name == "vs_on") return fw::Strategy::kVibrationSuppressionOn;
  if (name == "vs_off") return fw::Strategy::kVibrationSuppressionOff;
  if (name == "momentum") return fw::Strategy::kMomentumConservation;
  throw ConfigError("unknown strategy '" + std::string(name) + "' (vs_on, vs_off or momentum)");
}
std::string_view strategy_name(fw::Strategy s) {
  switch (s) {
    case fw::Strategy::kVibrationSuppressionOn: return "vs_on";
    case fw::Strategy::kVibrationSuppressionOff: return "vs_off";
    case fw::Strategy::kMomentumConservation: return "momentum";
  }
  return "unknown";
}

PlantKind parse_plant(std::string_view name) {
  if (name == "mujoco") {
    if (!mujoco_available())
      throw ConfigError("plant 'mujoco' is not built in (target flexarm_plant missing); use 'model'");
    return PlantKind::kMujoco;
  }
  if (name == "model") return PlantKind::kModel;
  throw ConfigError("unknown plant '" + std::string(name) + "' (mujoco or model)");
}
std::string_view plant_name(PlantKind p) { return p == PlantKind::kMujoco ? "mujoco" : "model"; }

ScalarKind parse_scalar(std::string_view name) {
  if (name == "double") return ScalarKind::kDouble;
  if (name == "float") return ScalarKind::kFloat;
  if (name == "fixed") return ScalarKind::kFixed;
  throw ConfigError("unknown scalar '" + std::string(name) + "' (double, float or fixed)");
}
std::string_view scalar_name(ScalarKind s) {
  switch (s) {
    case ScalarKind::kFloat: return "float";
    case ScalarKind::kFixed: return "fixed";
    case ScalarKind::kDouble: break;
  }
  return "double";
}

std::uint64_t control_period_ns(const SimConfig& cfg) {
  return static_cast<std::uint64_t>(std::llround(cfg.control_period_s * 1e6)) * hal::canopen::kNsPerUs;
}

bool mujoco_available() {
#ifdef FLEXARM_SIM_HAVE_MUJOCO
  return true;
#else
  return false;
#endif
}

void apply_toml_text(SimConfig& cfg, std::string_view text, const std::string& origin) {
  toml::table root;
  try {
    root = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << origin << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": TOML syntax error: " << e.description();
    throw ConfigError(os.str());
  }
  apply_table(cfg, root, origin);
}

void apply_toml_file(SimConfig& cfg, const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw ConfigError("scenario file '" + path + "' not found");
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << path << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": TOML syntax error: " << e.description();
    throw ConfigError(os.str());
  }
  const std::string before = cfg.scenario_name;
  try {
    cfg.scenario_name = checked_scenario_name(std::filesystem::path(path).stem().string(), path);
    apply_table(cfg, root, path);
  } catch (...) {
    cfg.scenario_name = before;
    throw;
  }
}

void apply_set(SimConfig& cfg, std::string_view assignment) {
  const std::string origin = "--set " + std::string(assignment);
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0) fail(origin, "expected name=value");
  std::string name(assignment.substr(0, eq));
  std::string value(assignment.substr(eq + 1));
  auto trim = [](std::string& s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front())) != 0) s.erase(s.begin());
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back())) != 0) s.pop_back();
  };
  trim(name);
  trim(value);
  if (value.empty()) fail(origin, "parameter '" + name + "' has no value");
  toml::table parsed;
  bool ok = false;
  try {
    parsed = toml::parse("v = " + value);
    ok = parsed.size() == 1 && parsed.get("v") != nullptr;
  } catch (const toml::parse_error&) {
    ok = false;
  }
  if (ok) {
    set_by_name(cfg, name, *parsed.get("v"), origin);
    return;
  }
  double d = 0.0;
  const auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), d);
  if (ec == std::errc() && p == value.data() + value.size()) {
    set_by_name(cfg, name, toml::value<double>(d), origin);
  } else {
    set_by_name(cfg, name, toml::value<std::string>(value), origin);
  }
}

void apply_number(SimConfig& cfg, std::string_view name, double value, const std::string& origin) {
  set_by_name(cfg, name, toml::value<double>(value), origin);
}

std::string shipped_scenario_dir() { return FLEXARM_SIM_SCENARIO_DIR; }

std::string resolve_scenario_path(const std::string& arg) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(arg, ec)) return arg;
  const std::filesystem::path shipped = std::filesystem::path(shipped_scenario_dir()) / (arg + ".toml");
  if (std::filesystem::is_regular_file(shipped, ec)) return shipped.string();
  throw ConfigError("scenario '" + arg + "' is neither a file nor a shipped scenario in " + shipped_scenario_dir());
}

std::vector<std::string> describe_parameters(const SimConfig& cfg) {
  std::vector<std::string> out;
  SimConfig c = cfg;
  char buf[256];
  fw::visit_params(c.control, [&](const char* n, double& v, double lo, double hi, const char* unit) {
    std::snprintf(buf, sizeof buf, "%-28s %-12g %s", n, v, range_text(lo, hi, unit).c_str());
    out.emplace_back(buf);
  });
  fw::visit_enum_params(c.control, [&](const char* n, int& v, int lo, int hi, const char* desc) {
    std::snprintf(buf, sizeof buf, "%-28s %-12d [%d, %d] %s", n, v, lo, hi, desc);
    out.emplace_back(buf);
  });
  auto num = [&](const ScenarioKey& k, double v, const char* table) {
    std::snprintf(buf, sizeof buf, "%-28s %-12g %s", (std::string(table) + k.name).c_str(), v,
                  range_text(k.lo, k.hi, k.unit).c_str());
    out.emplace_back(buf);
  };
  std::snprintf(buf, sizeof buf, "%-28s %-12s text", "scenario.name", c.scenario_name.c_str());
  out.emplace_back(buf);
  std::snprintf(buf, sizeof buf, "%-28s %-12s vs_on | vs_off | momentum", "scenario.strategy",
                std::string(strategy_name(c.scenario.strategy)).c_str());
  out.emplace_back(buf);
  num(kPathLength, c.scenario.path_length_m, "scenario.");
  num(kDuration, c.scenario.duration_s, "scenario.");
  num(kHold, c.hold_s, "scenario.");
  std::snprintf(buf, sizeof buf, "%-28s [%g, %g, %g] 3 x %s", "scenario.q0_deg", c.scenario.q0_rad[0] * 180.0 / kPi,
                c.scenario.q0_rad[1] * 180.0 / kPi, c.scenario.q0_rad[2] * 180.0 / kPi,
                range_text(kQ0.lo, kQ0.hi, kQ0.unit).c_str());
  out.emplace_back(buf);
  std::snprintf(buf, sizeof buf, "%-28s %-12s ideal | delayed-quantised | canopen", "sim.transport",
                std::string(transport_name(c.transport.kind)).c_str());
  out.emplace_back(buf);
  num(kTorqueStep, c.transport.torque_step_Nm, "sim.");
  num(kControlPeriod, c.control_period_s, "sim.");
  std::snprintf(buf, sizeof buf, "%-28s %-12s mujoco | model%s", "sim.plant", std::string(plant_name(c.plant)).c_str(),
                mujoco_available() ? "" : " (mujoco not built in)");
  out.emplace_back(buf);
  std::snprintf(buf, sizeof buf, "%-28s %-12s double | float | fixed (controller scalar)", "sim.scalar",
                std::string(scalar_name(c.scalar)).c_str());
  out.emplace_back(buf);
  return out;
}

namespace {
template <class T> void check_fits(const char* name, double v, const char* unit) {
  if constexpr (fx::is_fixed_v<T>) {
    if (!fx::representable<T>(v)) {
      throw ConfigError("--scalar fixed: " + std::string(name) + " = " + fmt_num(v) + " " + unit +
                        " is outside its fixed-point format Q" + std::to_string(31 + T::kExponent) + "." +
                        std::to_string(-T::kExponent) + " (|x| < " + fmt_num(std::ldexp(1.0, 31 + T::kExponent)) +
                        "; docs/fixed-point.md)");
    }
  }
}
}  // namespace

void check_scalar_ranges(const SimConfig& cfg) {
  if (cfg.scalar != ScalarKind::kFixed) return;
  using X = fw::FixedPoint;
  std::vector<double> values;
  fw::ControlParams<double> cd = cfg.control;
  fw::visit_params(cd, [&](auto&&, double& v, double, double, auto&&) { values.push_back(v); });
  fw::ControlParams<X> cx{};
  std::size_t i = 0;
  fw::visit_params(cx, [&](const char* name, auto& v, double, double, const char* unit) {
    check_fits<std::remove_reference_t<decltype(v)>>(name, values[i++], unit);
  });
  const fw::ScenarioParams<X> sx{};
  check_fits<decltype(sx.duration_s)>("scenario.duration_s", cfg.scenario.duration_s, "s");
  check_fits<decltype(sx.path_length_m)>("scenario.path_length_m", cfg.scenario.path_length_m, "m");
  for (int j = 0; j < 3; ++j) check_fits<fw::Angle_rad<X>>("scenario.q0_rad", cfg.scenario.q0_rad[j], "rad");
  // The law's time reaches duration + hold (+ a re-plan): Time_s holds 64 s.
  check_fits<fw::Time_s<X>>("scenario.duration_s + scenario.hold_s", cfg.scenario.duration_s + cfg.hold_s + 1.0, "s");
}

}  // namespace flexarm::sim
