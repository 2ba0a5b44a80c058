// flexarm-sim: command-line front end of flexarm_simlib. See docs/simulator.md.
//   flexarm-sim [SCENARIO] [--profile robust|paper] [--scalar double|float|fixed] [--set name=value]...
//               [--out DIR] [--plot]
//   flexarm-sim sweep --lengths LIST --durations LIST [--strategy momentum] [--scenario NAME|FILE]
//   flexarm-sim sweep --monte-carlo N [--seed S] [--shard K/N] [--draw I] [--scenario NAME|FILE]
//   flexarm-sim sweep-merge SHARD_DIR... --out DIR
//   flexarm-sim summary RUN_DIR... [--format text|rows|markdown]
// Exit status: 0 ok, 1 runtime error (plant, I/O), 2 bad command line or configuration
// (nothing runs), 3 the run ended on a controller fault (outputs are still written).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexarm/sim/config.hpp"
#include "flexarm/sim/output_file.hpp"
#include "flexarm/sim/recorder.hpp"
#include "flexarm/sim/run.hpp"
#include "flexarm/sim/montecarlo.hpp"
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

void fw_control_json(nlohmann::json& out, flexarm::fw::ControlParams<double> cp) {
  out = nlohmann::json::object();
  flexarm::fw::visit_params(cp, [&](const char* name, double& v, double, double, const char*) { out[name] = v; });
  flexarm::fw::visit_enum_params(cp, [&](const char* name, int& v, int, int, const char*) { out[name] = v; });
}

/// What a Monte Carlo run was (montecarlo.json): the merge checks that its shards agree.
nlohmann::json mc_meta(const SimConfig& base, const McOptions& o) {
  nlohmann::json j;
  j["scenario"] = base.scenario_name;
  j["profile"] = std::string(profile_name(base.profile));
  j["draws"] = o.draws;
  j["seed"] = o.seed;
  j["noise_lsb"] = o.noise_lsb;
  j["single_draw"] = o.single_draw;
  fw_control_json(j["control"], base.control);
  j["shard"] = std::to_string(o.shard_k) + "/" + std::to_string(o.shard_n);
  return j;
}

std::string mc_title(const nlohmann::json& meta) {
  std::ostringstream t;
  t << "scenario " << meta["scenario"].get<std::string>() << ", profile " << meta["profile"].get<std::string>() << ", "
    << meta["draws"].get<std::size_t>() << " draws, seed " << meta["seed"].get<std::uint64_t>() << ", noise "
    << meta["noise_lsb"].get<double>() << " LSB";
  if (meta["shard"] != "1/1") t << ", shard " << meta["shard"].get<std::string>();
  return t.str();
}

int write_mc_outputs(const std::string& dir, const nlohmann::json& meta, const std::vector<McRow>& rows,
                     const std::string& csv_text, bool quiet) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  std::ostringstream md;
  write_mc_markdown(md, rows, mc_title(meta));
  if (write_text(dir + "/montecarlo.csv", csv_text) != 0 || write_text(dir + "/montecarlo.md", md.str()) != 0 ||
      write_text(dir + "/montecarlo.json", meta.dump(2) + "\n") != 0) {
    return 1;
  }
  if (!quiet) std::cout << md.str() << "\nwrote " << dir << "/montecarlo.md, montecarlo.csv and montecarlo.json\n";
  return 0;
}

/// flexarm-sim summary RUN... --format text|rows|markdown: the one formatter of a run's
/// summary (recorder.hpp) on finished runs. Exit 1 naming the file if one cannot be read.
int print_summaries(const std::vector<std::string>& paths, const std::string& format) {
  std::vector<Summary> runs;
  for (const std::string& p : paths) {
    const std::filesystem::path file =
        std::filesystem::is_directory(p) ? std::filesystem::path(p) / "summary.json" : std::filesystem::path(p);
    std::ifstream in(file);
    if (!in) {
      std::cerr << "flexarm-sim: error: summary: cannot read " << file.string() << '\n';
      return 1;
    }
    try {
      runs.push_back(summary_from_json(nlohmann::json::parse(in)));
    } catch (const std::exception& e) {
      std::cerr << "flexarm-sim: error: summary: " << file.string() << ": " << e.what() << '\n';
      return 1;
    }
  }
  if (format == "markdown") {
    print_summary_markdown(std::cout, runs);
    return 0;
  }
  for (const Summary& s : runs) {
    if (format == "rows")
      print_summary_rows(std::cout, s);
    else
      print_summary(std::cout, s);
  }
  return 0;
}

/// flexarm-sim sweep-merge DIR... --out DIR: the shards of one Monte Carlo run into its result.
int merge_shards(const std::vector<std::string>& dirs, const std::string& out_dir, bool quiet) {
  nlohmann::json meta;
  std::vector<McRow> rows;
  std::string csv;
  try {
    for (const std::string& d : dirs) {
      std::ifstream in(d + "/montecarlo.json");
      nlohmann::json m = nlohmann::json::parse(in, nullptr, false);
      if (!in || m.is_discarded() || !m.contains("shard"))
        throw ConfigError(d + "/montecarlo.json: missing or not JSON");
      m["shard"] = "1/1";
      if (meta.is_null()) meta = m;
      if (m != meta)
        throw ConfigError(d + ": a shard of a different run (scenario, profile, draws, seed, noise or control differ)");
    }
    rows = merge_montecarlo(dirs, csv);
    const auto draws = meta["draws"].get<std::size_t>();
    const auto single = meta["single_draw"].get<long>();
    const std::size_t want = single >= 0 ? 1 : draws;
    if (rows.size() != want) {
      throw ConfigError("sweep-merge: the shards hold " + std::to_string(rows.size()) + " of the " +
                        std::to_string(want) + " draws");
    }
  } catch (const ConfigError& e) {
    std::cerr << "flexarm-sim: error: " << e.what() << '\n';
    return 2;
  }
  return write_mc_outputs(out_dir, meta, rows, csv, quiet);
}

int run_main(int argc, char** argv) {
  CLI::App app{"flexarm-sim: offline closed-loop simulator of the flexarm controller (Hara et al., Sec. IV.C)"};
  app.fallthrough();
  CommonOptions common;
  std::string scenario_arg;
  std::string out_dir;
  bool plot = false;
  bool list = false;
  bool quiet = false;

  app.add_option("scenario", scenario_arg,
                 "Scenario TOML file, or a shipped scenario name (fig3, fig4, fig6, fig7, fig7-com, fig7-anticipate)");
  app.add_option("--profile", common.profile, "Base controller parameters")
      ->check(CLI::IsMember({"robust", "paper"}))
      ->capture_default_str();
  app.add_option("--set", common.sets,
                 "Override NAME=VALUE (repeatable): a control parameter name, scenario.<key> or sim.<key>; "
                 "see --list");
  app.add_option("--transport", common.transport,
                 "Controller-to-drive transport: ideal; delayed-quantised (1-period delay, "
                 "torque quantisation); canopen (flexarm-ctl's CANopen loop "
                 "against the emulated drives and gauge, in-process lock-step)")
      ->check(CLI::IsMember({"ideal", "delayed-quantised", "canopen", "can"}));
  app.add_option(
         "--torque-step", common.torque_step,
         "Torque quantisation step of --transport delayed-quantised [Nm] (default: one CiA 402 torque LSB, 1e-5)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--plant", common.plant, "Plant: mujoco (plant_sim) or model (the controller's own rigid model)")
      ->check(CLI::IsMember({"mujoco", "model"}));
  app.add_option("--scalar", common.scalar,
                 "Controller scalar type: double (default), float or fixed (control law, estimator, cycle; the plant "
                 "stays double)");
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
  sweep->add_option("--lengths", lengths,
                    "Path lengths [m]: a,b,c or start:step:stop (required without --monte-carlo)");
  sweep->add_option("--durations", durations,
                    "Durations [s]: a,b,c or start:step:stop (required without --monte-carlo)");
  sweep->add_option("--strategy", strategy, "Strategy under test")
      ->check(CLI::IsMember({"vs_on", "vs_off", "momentum"}))
      ->capture_default_str();
  sweep->add_option("--scenario", sweep_scenario, "Base scenario (q0, hold, [control]); default: built-in defaults");
  sweep->add_option("--workers", workers, "Worker threads")->check(CLI::Range(1U, 64U))->capture_default_str();
  sweep->add_flag("--no-progress", no_progress, "No progress bar on stderr");
  McOptions mc;
  std::string shard;
  sweep
      ->add_option("--monte-carlo", mc.draws,
                   "Monte Carlo: N draws of the plant's parameters around Table I (+-10 % masses and inertias, "
                   "+-20 % k_b, d_b) with CAN sensor noise, on the --scenario; no --lengths/--durations")
      ->check(CLI::Range(std::size_t{1}, kMaxMcDraws));
  sweep->add_option("--seed", mc.seed, "Monte Carlo base seed (draw i uses splitmix64(seed + i))")
      ->capture_default_str();
  sweep->add_option("--shard", shard,
                    "Monte Carlo shard K/N: the draws i with i % N == K - 1 (merge with sweep-merge)");
  sweep->add_option("--draw", mc.single_draw, "Monte Carlo: rerun only draw I (0-based)")
      ->check(CLI::NonNegativeNumber);
  sweep->add_option("--noise-lsb", mc.noise_lsb, "Monte Carlo sensor noise, standard deviation in CAN LSBs")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  CLI::App* merge = app.add_subcommand("sweep-merge", "Merge the shard directories of one Monte Carlo sweep");
  std::vector<std::string> merge_dirs;
  merge->add_option("dirs", merge_dirs, "Shard output directories (each with montecarlo.csv/json)")->required();

  CLI::App* summary = app.add_subcommand("summary", "Print the summary of finished runs from their summary.json");
  std::vector<std::string> summary_paths;
  std::string summary_format = "text";
  summary->add_option("runs", summary_paths, "Run output directories (or their summary.json files)")->required();
  summary
      ->add_option("--format", summary_format,
                   "text: flexarm-sim's own summary; rows: the demo's key quantities (tools/run-demo.sh); "
                   "markdown: docs/results.md's table, one row per run (tools/make-results.sh)")
      ->check(CLI::IsMember({"text", "rows", "markdown"}))
      ->capture_default_str();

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

  if (summary->parsed()) return print_summaries(summary_paths, summary_format);

  if (merge->parsed()) {
    if (out_dir.empty()) {
      std::cerr << "flexarm-sim: error: sweep-merge needs --out DIR\n";
      return 2;
    }
    return merge_shards(merge_dirs, out_dir, quiet);
  }

  if (sweep->parsed() && mc.draws > 0) {
    SimConfig base;
    try {
      if (!scenario_arg.empty()) throw ConfigError("give the sweep's base scenario with 'sweep --scenario NAME|FILE'");
      if (sweep->count("--strategy") > 0)
        throw ConfigError(
            "sweep --monte-carlo runs the --scenario's own strategy: no --strategy (use --set scenario.strategy=...)");
      if (!lengths.empty() || !durations.empty())
        throw ConfigError(
            "sweep --monte-carlo runs the --scenario as it is: no --lengths/--durations (use --set "
            "scenario.path_length_m=...)");
      if (!common.plant.empty() && common.plant != "model")
        throw ConfigError(
            "sweep --monte-carlo runs the model plant with drawn parameters (the MuJoCo plant's model is fixed): not "
            "--plant " +
            common.plant);
      base = build_config(common, sweep_scenario);
      check_scalar_ranges(base);
      if (base.transport.kind == TransportKind::kCanopen)
        throw ConfigError("sweep: --transport canopen is not supported (ideal or can)");
      if (!shard.empty()) parse_shard(shard, mc.shard_k, mc.shard_n);
      if (mc.single_draw >= 0 && static_cast<std::size_t>(mc.single_draw) >= mc.draws) {
        throw ConfigError("--draw " + std::to_string(mc.single_draw) + " is not below --monte-carlo " +
                          std::to_string(mc.draws));
      }
    } catch (const ConfigError& e) {
      std::cerr << "flexarm-sim: error: " << e.what() << '\n';
      return 2;
    }
    mc.workers = workers;
    mc.progress = !no_progress;
    if (out_dir.empty()) {
      out_dir = "out/montecarlo-" + base.scenario_name + "-" + common.profile;
      if (mc.shard_n > 1) out_dir += "-shard" + std::to_string(mc.shard_k) + "of" + std::to_string(mc.shard_n);
      if (mc.single_draw >= 0) out_dir += "-draw" + std::to_string(mc.single_draw);
    }
    const std::vector<McRow> rows = run_montecarlo(base, mc);
    std::ostringstream csv;
    write_mc_csv(csv, rows);
    return write_mc_outputs(out_dir, mc_meta(base, mc), rows, csv.str(), quiet);
  }

  if (sweep->parsed()) {
    SimConfig base;
    SweepOptions opt;
    try {
      if (!scenario_arg.empty()) throw ConfigError("give the sweep's base scenario with 'sweep --scenario FILE'");
      if (lengths.empty() || durations.empty())
        throw ConfigError("sweep needs --lengths and --durations (or --monte-carlo N)");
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
      if (base.transport.kind == TransportKind::kCanopen)
        throw ConfigError("sweep: --transport canopen is not supported (ideal or delayed-quantised)");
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
    if (write_text(out_dir + "/sweep.md", md.str()) != 0 || write_text(out_dir + "/sweep.csv", csv.str()) != 0)
      return 1;
    if (!quiet) std::cout << md.str() << "\nwrote " << out_dir << "/sweep.md and sweep.csv\n";
    return 0;
  }

  SimConfig cfg;
  try {
    cfg = build_config(common, scenario_arg);
    check_scalar_ranges(cfg);
    if (cfg.transport.kind == TransportKind::kCanopen && cfg.plant != PlantKind::kMujoco) {
      throw ConfigError(
          "transport canopen runs the emulated CANopen nodes around the MuJoCo plant: --plant model is not available "
          "with it");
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
                << cr.incomplete_cycles << " incomplete, " << cr.syncs << " SYNCs, run from SYNC " << cr.run_start_sync
                << ", virtual wall " << cr.virtual_wall_s << " s\n";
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
    if (!msg.empty())
      std::cerr << "flexarm-sim: " << msg << '\n';
    else if (!quiet)
      std::cout << "  plots             " << out_dir << "/fig_*.png\n";
  }
  return r.summary.fault ? 3 : 0;
}

}  // namespace

// An exception that escaped (out of memory, a library's error) is a run-time error with
// its message, exit 1 (the header's "runtime error"), not std::terminate.
int main(int argc, char** argv) {
  try {
    return run_main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-sim: error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "flexarm-sim: error: unknown exception\n");
  }
  return 1;
}
