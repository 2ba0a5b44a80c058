// flexarm-sim: command-line front end of flexarm_simlib. See docs/simulator.md.
//   flexarm-sim [SCENARIO] [--profile robust|paper] [--scalar double|float|fixed] [--set name=value]...
//               [--out DIR] [--plot]
//   flexarm-sim sweep --lengths LIST --durations LIST [--strategy momentum] [--scenario FILE]
// Exit status: 0 ok, 1 runtime error (plant, I/O), 2 bad command line or configuration
// (nothing runs), 3 the run ended on a controller fault (outputs are still written).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "flexarm/sim/config.hpp"
#include "flexarm/sim/output_file.hpp"
#include "flexarm/sim/recorder.hpp"
#include "flexarm/sim/run.hpp"
#include "flexarm/sim/sweep.hpp"
#include "flexarm/sim/canopen_run.hpp"

namespace {

using namespace flexarm::sim;

struct CommonOptions {
  std::string profile = "robust";
  std::vector<std::string> sets;
  std::string transport;
  double torque_step = -1.0;
  std::string plant;
  std::string scalar;
};

SimConfig build_config(const CommonOptions& o, const std::string& scenario_arg) {
  SimConfig cfg = make_config(parse_profile(o.profile));
  if (!scenario_arg.empty()) apply_toml_file(cfg, resolve_scenario_path(scenario_arg));
  if (!o.transport.empty()) cfg.transport.kind = parse_transport(o.transport);
  if (o.torque_step >= 0.0) apply_number(cfg, "sim.torque_step_Nm", o.torque_step, "--torque-step");
  if (!o.plant.empty()) cfg.plant = parse_plant(o.plant);
  if (!o.scalar.empty()) cfg.scalar = parse_scalar(o.scalar);
  for (const std::string& s : o.sets) apply_set(cfg, s);
  return cfg;
}

int write_text(const std::string& path, const std::string& text) {
  if (const std::string e = write_file(path, text); !e.empty()) {
    std::cerr << "flexarm-sim: error: " << e << '\n';
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm-sim: offline closed-loop simulator of the flexarm controller (Hara et al., Sec. IV.C)"};
  app.fallthrough();
  CommonOptions common;
  std::string scenario_arg;
  std::string out_dir;
  bool plot = false;
  bool list = false;
  bool quiet = false;

  app.add_option("scenario", scenario_arg,
                 "Scenario TOML file, or a shipped scenario name (fig3, fig4, fig6, fig7)");
  app.add_option("--profile", common.profile, "Base controller parameters")
      ->check(CLI::IsMember({"robust", "paper"}))
      ->capture_default_str();
  app.add_option("--set", common.sets,
                 "Override NAME=VALUE (repeatable): a control parameter name, scenario.<key> or sim.<key>; "
                 "see --list");
  app.add_option("--transport", common.transport, "Controller-to-drive transport: ideal; delayed-quantised (1-period delay, "
                                                    "torque quantisation); canopen (flexarm-ctl's CANopen loop "
                                                    "against the emulated drives and gauge, in-process lock-step)")
      ->check(CLI::IsMember({"ideal", "delayed-quantised", "canopen", "can"}));
  app.add_option("--torque-step", common.torque_step, "Torque quantisation step of --transport delayed-quantised [Nm] (default: one CiA 402 torque LSB, 1e-5)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--plant", common.plant, "Plant: mujoco (plant_sim) or model (the controller's own rigid model)")
      ->check(CLI::IsMember({"mujoco", "model"}));
  app.add_option("--scalar", common.scalar,
                 "Controller scalar type: double (default), float or fixed (control law, estimator, cycle; the plant stays double)");
  app.add_option("--out", out_dir, "Output directory (default out/<scenario>-<profile>)");
  app.add_flag("--plot", plot, "Write figure PNGs with tools/plot_run.py (/usr/bin/python3 + matplotlib)");
  app.add_flag("--list", list, "List every settable parameter with its value and range, then exit");
  app.add_flag("-q,--quiet", quiet, "No summary on stdout");

  CLI::App* sweep = app.add_subcommand("sweep", "Sweep path lengths x durations; compare with vs_off");
  std::string lengths;
  std::string durations;
  std::string strategy = "momentum";
  std::string sweep_scenario;
  unsigned workers = 2;
  bool no_progress = false;
  sweep->add_option("--lengths", lengths, "Path lengths [m]: a,b,c or start:step:stop")->required();
  sweep->add_option("--durations", durations, "Durations [s]: a,b,c or start:step:stop")->required();
  sweep->add_option("--strategy", strategy, "Strategy under test")
      ->check(CLI::IsMember({"vs_on", "vs_off", "momentum"}))
      ->capture_default_str();
  sweep->add_option("--scenario", sweep_scenario, "Base scenario (q0, hold, [control]); default: built-in defaults");
  sweep->add_option("--workers", workers, "Worker threads")->check(CLI::Range(1U, 64U))->capture_default_str();
  sweep->add_flag("--no-progress", no_progress, "No progress bar on stderr");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }

  if (sweep->parsed()) {
    SimConfig base;
    SweepOptions opt;
    try {
      if (!scenario_arg.empty()) throw ConfigError("give the sweep's base scenario with 'sweep --scenario FILE'");
      base = build_config(common, sweep_scenario);
      opt.lengths_m = parse_value_list(lengths, "--lengths");
      opt.durations_s = parse_value_list(durations, "--durations");
      if (opt.lengths_m.size() > kMaxSweepPoints / opt.durations_s.size()) {
        throw ConfigError("sweep: " + std::to_string(opt.lengths_m.size()) + " lengths x " +
                          std::to_string(opt.durations_s.size()) + " durations is more than " +
                          std::to_string(kMaxSweepPoints) + " points");
      }
      for (double l : opt.lengths_m) apply_number(base, "scenario.path_length_m", l, "--lengths");
      for (double d : opt.durations_s) apply_number(base, "scenario.duration_s", d, "--durations");
      for (double l : opt.lengths_m) {
        for (double d : opt.durations_s) {
          SimConfig one = base;
          one.scenario.path_length_m = l;
          one.scenario.duration_s = d;
          check_scalar_ranges(one);
        }
      }
      opt.strategy = parse_strategy(strategy);
      if (base.transport.kind == TransportKind::kCanopen) throw ConfigError("sweep: --transport canopen is not supported (ideal or delayed-quantised)");
    } catch (const ConfigError& e) {
      std::cerr << "flexarm-sim: error: " << e.what() << '\n';
      return 2;
    }
    opt.workers = workers;
    opt.progress = !no_progress;
    if (out_dir.empty()) out_dir = "out/sweep-" + strategy + "-" + common.profile;
    const std::vector<SweepRow> rows = run_sweep(base, opt);
    std::error_code ec;
    std::filesystem::create_directories(out_dir, ec);
    std::ostringstream md;
    std::ostringstream csv;
    write_sweep_markdown(md, rows, base, opt);
    write_sweep_csv(csv, rows);
    if (write_text(out_dir + "/sweep.md", md.str()) != 0 || write_text(out_dir + "/sweep.csv", csv.str()) != 0) return 1;
    if (!quiet) std::cout << md.str() << "\nwrote " << out_dir << "/sweep.md and sweep.csv\n";
    return 0;
  }

  SimConfig cfg;
  try {
    cfg = build_config(common, scenario_arg);
    check_scalar_ranges(cfg);
    if (cfg.transport.kind == TransportKind::kCanopen && cfg.plant != PlantKind::kMujoco) {
      throw ConfigError("transport canopen runs the emulated CANopen nodes around the MuJoCo plant: --plant model is not available with it");
    }
  } catch (const ConfigError& e) {
    std::cerr << "flexarm-sim: error: " << e.what() << '\n';
    return 2;
  }
  if (list) {
    for (const std::string& l : describe_parameters(cfg)) std::cout << l << '\n';
    return 0;
  }
  if (out_dir.empty()) out_dir = "out/" + cfg.scenario_name + "-" + common.profile;

  // timeseries.csv is streamed as the run records it (a 2000 s run does not hold its
  // 2e6 samples in RAM), under its temporary name until the run is complete.
  OutputFile csv;
  try {
    open_timeseries(out_dir, csv);
  } catch (const std::exception& e) {
    std::cerr << "flexarm-sim: error: " << e.what() << '\n';
    return 1;
  }
  cfg.timeseries_csv = &csv.stream();
  RunResult r;
  if (cfg.transport.kind == TransportKind::kCanopen) {
    CanopenOptions copt;
    copt.truth_csv = out_dir + "/truth.csv";
    copt.keep_truth = false;
    CanopenResult cr = run_canopen(cfg, copt);
    r = std::move(cr.run);
    if (r.ok() && !quiet) {
      std::cout << "  canopen           " << cr.cycles << " cycles (" << cr.run_cycles << " running), "
                << cr.incomplete_cycles << " incomplete, " << cr.syncs << " SYNCs, run from SYNC "
                << cr.run_start_sync << ", virtual wall " << cr.virtual_wall_s << " s\n";
    }
  } else {
    r = run_scenario(cfg);
  }
  if (!r.ok()) {
    std::cerr << "flexarm-sim: error: " << r.error << '\n';
    return 1;
  }
  try {
    write_outputs(out_dir, r, &csv);
  } catch (const std::exception& e) {
    std::cerr << "flexarm-sim: error: " << e.what() << '\n';
    return 1;
  }
  if (!quiet) {
    print_summary(std::cout, r.summary);
    std::cout << "  outputs           " << out_dir << "/timeseries.csv, summary.json"
              << (cfg.transport.kind == TransportKind::kCanopen ? ", truth.csv" : "") << '\n';
  }
  if (plot) {
    const std::string msg = run_plot_script(out_dir);
    if (!msg.empty()) std::cerr << "flexarm-sim: " << msg << '\n';
    else if (!quiet) std::cout << "  plots             " << out_dir << "/fig_*.png\n";
  }
  return r.summary.fault ? 3 : 0;
}
