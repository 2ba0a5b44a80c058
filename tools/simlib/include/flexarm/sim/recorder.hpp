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
/// One screen of text.
void print_summary(std::ostream& os, const Summary& s);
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
