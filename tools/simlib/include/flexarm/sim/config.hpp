// Simulation configuration: which scenario, which controller parameters, which plant and
// transport. Built from a profile (paper/robust), then a TOML scenario file, then
// --set name=value overrides, in that order. Every error (unknown name, wrong type,
// out-of-range value, unreadable file) throws ConfigError whose message names the
// parameter and, for numbers, the allowed range.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "flexarm/fw/params.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/sim/transport.hpp"

namespace flexarm::sim {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Profile { kRobust, kPaper };
/// The controller's scalar type (fw::control_step<S>, fw::Cycle<S>); the plant and the
/// recorder stay double, the values cross through fw::from_double / fw::to_double.
enum class ScalarKind { kDouble, kFloat, kFixed };
enum class PlantKind {
  kMujoco,  ///< plant_sim's MuJoCo plant (independent physics); default when built in
  kModel,   ///< the controller's own rigid-body model integrated with RK4 (tests, fallback)
};

/// Noise and quantisation of the measured joint angles, joint speeds and base deflection at
/// the CAN resolutions (encoder 2^20 counts/rev, 0x2010 velocity LSB, 1 nm gauge; hal/units.hpp):
/// additive Gaussian noise of noise_lsb LSBs, then rounding to the LSB. The base velocity and
/// acceleration (no sensor on the bus; the HIL estimates them) are passed as the plant's.
struct SensorNoise {
  bool enabled = false;
  double noise_lsb = 1.0;
  std::uint64_t seed = 1;
};

struct SimConfig {
  std::string scenario_name = "custom";
  Profile profile = Profile::kRobust;
  fw::ArmParams<double> arm{};
  fw::ControlParams<double> control = fw::robust_profile<double>();
  fw::ScenarioParams<double> scenario{};
  /// Time simulated after the end of the (possibly re-planned) motion, s.
  double hold_s = 10.0;
  /// Control period, s (sim.control_period_s; default 0x1006 = hal::canopen::kCyclePeriod_us,
  /// 1 kHz; the plant integrates at its own 10 kHz inside). The ideal loop's step, the
  /// canopen transport's SYNC period and the estimator's sample period all follow it.
  double control_period_s = hal::canopen::kCyclePeriod_s;
  TransportConfig transport{};
  PlantKind plant = default_plant();
  /// The plant's own parameters when they differ from the controller's (Monte Carlo,
  /// montecarlo.hpp); unset: the plant is built from `arm`. Only the model plant takes them.
  std::optional<fw::ArmParams<double>> plant_arm;
  /// Sensor stage of the ideal / can loop (Monte Carlo): off by default (the controller
  /// sees the plant's true state).
  SensorNoise sensor{};
  /// scenario.fold_planner: run the fold planner (fold_planner.hpp) before the motion
  /// and use its plan (scenario.fold_plan) unless a plan is already set.
  bool fold_planner = false;
  /// The controller's scalar (--scalar, sim.scalar).
  ScalarKind scalar = ScalarKind::kDouble;
  /// Keep the per-cycle time series in RunResult::samples (needed for the CSV unless it
  /// is streamed to timeseries_csv).
  bool record_timeseries = true;
  /// When set: the recorder writes timeseries.csv's header and every row here as it
  /// records them (write_csv's bytes), and keeps no samples in RAM (a 2000 s run holds
  /// 2e6 samples). Not owned.
  std::ostream* timeseries_csv = nullptr;

  static PlantKind default_plant();
};

/// Base configuration of a profile (ControlParams from robust_profile()/paper_profile()).
SimConfig make_config(Profile profile);

Profile parse_profile(std::string_view name);  // "robust" | "paper"
std::string_view profile_name(Profile p);
fw::Strategy parse_strategy(std::string_view name);  // "vs_on" | "vs_off" | "momentum"
std::string_view strategy_name(fw::Strategy s);
PlantKind parse_plant(std::string_view name);  // "mujoco" | "model"
std::string_view plant_name(PlantKind p);
ScalarKind parse_scalar(std::string_view name);  // "double" | "float" | "fixed"
std::string_view scalar_name(ScalarKind s);

/// control_period_s in ns (whole microseconds, as 0x1006; checked when it is set).
std::uint64_t control_period_ns(const SimConfig& cfg);
/// Whether the MuJoCo plant was compiled in.
bool mujoco_available();

/// Applies a scenario TOML file (tables [scenario], [control], [sim]). The scenario
/// name defaults to the file's stem.
void apply_toml_file(SimConfig& cfg, const std::string& path);
/// Same, from TOML text (origin is used in messages).
void apply_toml_text(SimConfig& cfg, std::string_view text, const std::string& origin);

/// Applies one "name=value" override. Names: the visit_params / visit_enum_params names
/// (optionally prefixed "control."), "scenario.<key>", "sim.<key>". The value is read
/// as a TOML value (200, 2e4, "text", [0, 20, 20]); an unquoted word is taken as a string.
void apply_set(SimConfig& cfg, std::string_view assignment);
/// Sets one number parameter to exactly this double (no text round trip), with the range
/// check of apply_set; origin names the option in messages ("--torque-step").
void apply_number(SimConfig& cfg, std::string_view name, double value, const std::string& origin);
/// --scalar fixed: every parameter must fit its quantity's fixed-point format (a
/// saturated gain or duration would change the controller silently). Throws ConfigError
/// naming the first that does not; no-op for double and float.
void check_scalar_ranges(const SimConfig& cfg);

/// Resolves a scenario argument: an existing file path, or the name of a shipped
/// scenario ("fig7" -> fig7.toml in shipped_scenario_dir()). Throws ConfigError if neither exists.
std::string resolve_scenario_path(const std::string& arg);
std::string shipped_scenario_dir();

/// Every settable name with its current value, range and unit, one per line (--list).
std::vector<std::string> describe_parameters(const SimConfig& cfg);

}  // namespace flexarm::sim
