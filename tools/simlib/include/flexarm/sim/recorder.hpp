// Outputs of a run: timeseries.csv, summary.json, the stdout summary.
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "flexarm/sim/output_file.hpp"
#include "flexarm/sim/run.hpp"

namespace flexarm::sim {

/// CSV column names, in order (first is t_s).
const std::vector<std::string>& csv_columns();
/// Writes the header and one row per sample; doubles in shortest round-trip form.
void write_csv(std::ostream& os, const std::vector<Sample>& samples);
/// The same, one piece at a time (SimConfig::timeseries_csv streams with these).
void write_csv_header(std::ostream& os);
void write_csv_row(std::ostream& os, const Sample& x);
nlohmann::json summary_json(const Summary& s);
/// A summary.json read back (the inverse of summary_json for what the views below show:
/// everything but the control parameters).
/// Throws std::runtime_error naming the missing or mistyped field.
Summary summary_from_json(const nlohmann::json& j);
// The three views of a run's summary, the only formatters of it (flexarm-sim and
// flexarm-ctl print the first; `flexarm-sim summary` prints any of them from
// summary.json files for tools/run-demo.sh and tools/make-results.sh):
/// One screen of text (flexarm-sim, flexarm-ctl).
void print_summary(std::ostream& os, const Summary& s);
/// The demo's key quantities, one "  name  value" row each (tools/run-demo.sh).
void print_summary_rows(std::ostream& os, const Summary& s);
/// docs/results.md's summary table: a Markdown header and one row per run
/// (tools/make-results.sh).
void print_summary_markdown(std::ostream& os, const std::vector<Summary>& runs);
/// The fold plan's gains, "c0, c1, ..." (%.4g each; empty without a plan).
std::string fold_gains_text(const Summary& s);
/// Writes timeseries.csv and summary.json into dir (created). Throws std::runtime_error.
/// streamed: the timeseries.csv the run wrote its rows into (open_timeseries); it is
/// committed instead of writing r.samples.
void write_outputs(const std::string& dir, const RunResult& r, OutputFile* streamed = nullptr);
/// Creates dir and opens dir/timeseries.csv for a run that streams its rows
/// (SimConfig::timeseries_csv = &f.stream()). Throws std::runtime_error.
void open_timeseries(const std::string& dir, OutputFile& f);

/// Runs tools/plot_run.py with /usr/bin/python3 on dir. Never throws; returns a message
/// (empty on success) explaining why plotting was skipped or failed.
std::string run_plot_script(const std::string& dir);

}  // namespace flexarm::sim
