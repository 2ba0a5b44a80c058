// Recorders: timeseries.csv, summary.json, stdout summary, plot script invocation.
#include "flexarm/sim/recorder.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <optional>
#include <stdexcept>
#include <utility>

#include "flexarm/fw/control_law.hpp"

namespace flexarm::sim {
namespace {

void put(std::string& line, double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  line.append(buf, res.ptr);
}
void put(std::string& line, long long v) {
  char buf[24];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  line.append(buf, res.ptr);
}

nlohmann::json opt(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

/// One printf-formatted line; the attribute lets the compiler check every caller's
/// literal format (a clang -Wformat-nonliteral build rejects a format passed on as a
/// plain pointer).
[[gnu::format(printf, 2, 3)]] void print_line(std::ostream& os, const char* fmt, ...) {
  char buf[512];
  std::va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  os << buf << '\n';
}

bool is_figure(const std::filesystem::path& p) {
  return p.filename().string().rfind("fig_", 0) == 0 && p.extension() == ".png";
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'')
      q += "'\\''";
    else
      q += c;
  }
  return q + "'";
}

}  // namespace

const std::vector<std::string>& csv_columns() {
  static const std::vector<std::string> cols{"t_s",
                                             "com_vx_m_s",
                                             "com_vx_abs_m_s",
                                             "base_x_m",
                                             "base_v_m_s",
                                             "base_a_m_s2",
                                             "det_a",
                                             "beta",
                                             "q1_rad",
                                             "q2_rad",
                                             "q3_rad",
                                             "q1d_rad_s",
                                             "q2d_rad_s",
                                             "q3d_rad_s",
                                             "tau1_Nm",
                                             "tau2_Nm",
                                             "tau3_Nm",
                                             "tau1_applied_Nm",
                                             "tau2_applied_Nm",
                                             "tau3_applied_Nm",
                                             "tip_x_m",
                                             "tip_y_m",
                                             "tip_y_error_m",
                                             "tip_vx_m_s",
                                             "s",
                                             "mode",
                                             "flags"};
  return cols;
}

void write_csv_header(std::ostream& os) {
  std::string line;
  for (std::size_t i = 0; i < csv_columns().size(); ++i) {
    if (i > 0) line += ',';
    line += csv_columns()[i];
  }
  line += '\n';
  os << line;
}

void write_csv_row(std::ostream& os, const Sample& x) {
  std::string line;
  line.reserve(512);
  for (double v : {x.t_s,
                   x.com_vx_m_s,
                   x.com_vx_abs_m_s,
                   x.base_x_m,
                   x.base_v_m_s,
                   x.base_a_m_s2,
                   x.det_a,
                   x.beta,
                   x.q_rad[0],
                   x.q_rad[1],
                   x.q_rad[2],
                   x.qd_rad_s[0],
                   x.qd_rad_s[1],
                   x.qd_rad_s[2],
                   x.tau_Nm[0],
                   x.tau_Nm[1],
                   x.tau_Nm[2],
                   x.tau_applied_Nm[0],
                   x.tau_applied_Nm[1],
                   x.tau_applied_Nm[2],
                   x.tip_x_m,
                   x.tip_y_m,
                   x.tip_y_error_m,
                   x.tip_vx_m_s,
                   x.s}) {
    put(line, v);
    line += ',';
  }
  put(line, static_cast<long long>(x.mode));
  line += ',';
  put(line, static_cast<long long>(x.flags));
  line += '\n';
  os << line;
}

void write_csv(std::ostream& os, const std::vector<Sample>& samples) {
  write_csv_header(os);
  for (const Sample& x : samples) write_csv_row(os, x);
}

nlohmann::json summary_json(const Summary& s) {
  nlohmann::json j;
  j["scenario"] = s.scenario;
  j["profile"] = s.profile;
  j["strategy"] = s.strategy;
  j["plant"] = s.plant;
  j["transport"] = s.transport;
  j["scalar"] = s.scalar;
  j["duration_s"] = s.duration_s;
  j["path_length_m"] = s.path_length_m;
  j["hold_s"] = s.hold_s;
  j["simulated_s"] = s.simulated_s;
  j["cycles"] = s.cycles;
  j["wall_s"] = s.wall_s;
  j["peak_base_deflection_m"] = s.peak_base_deflection_m;
  j["rms_base_deflection_m"] = s.rms_base_deflection_m;
  j["peak_base_accel_m_s2"] = s.peak_base_accel_m_s2;
  j["t_in_s"] = opt(s.t_in_s);
  j["t_out_s"] = opt(s.t_out_s);
  nlohmann::json iv = nlohmann::json::array();
  for (const Interval& i : s.neighbourhood) {
    iv.push_back(
        {{"t_in_s", i.t_in_s}, {"t_out_s", i.t_out_s >= 0.0 ? nlohmann::json(i.t_out_s) : nlohmann::json(nullptr)}});
  }
  j["neighbourhood_intervals"] = iv;
  j["det_a_sign_changes"] = s.det_a_sign_changes;
  j["crossed_cleanly"] = s.crossed_cleanly();
  j["max_tip_y_error_m"] = s.max_tip_y_error_m;
  j["final_tip_error_m"] = s.final_tip_error_m;
  j["peak_torque_Nm"] = s.peak_torque_Nm;
  j["peak_torque_rate_Nm_s"] = s.peak_torque_rate_Nm_s;
  j["motion_time_s"] = s.motion_time_s;
  j["final_com_speed_m_s"] = s.final_com_speed_m_s;
  if (!s.fold_anticipation.empty()) {  // only with a fold plan: every other summary stays as it was
    j["fold_anticipation"] = s.fold_anticipation;
    nlohmann::json per = nlohmann::json::array();
    for (const Interval& i : s.neighbourhood) per.push_back(i.sign_changes);
    j["sign_changes_per_neighbourhood"] = per;
    j["sign_changes_outside"] = s.sign_changes_outside;
    j["crossed_every_fold_cleanly"] = s.crossed_every_fold_cleanly();
  }
  j["fault"] = s.fault ? nlohmann::json(*s.fault) : nlohmann::json(nullptr);
  j["fault_time_s"] = opt(s.fault_time_s);
  nlohmann::json p = nlohmann::json::object();
  for (const auto& [name, v] : s.parameters) p[name] = v;
  j["control"] = p;
  return j;
}

void print_summary(std::ostream& os, const Summary& s) {
  print_line(os, "flexarm-sim  scenario %s  profile %s  strategy %s  plant %s  transport %s  scalar %s",
             s.scenario.c_str(), s.profile.c_str(), s.strategy.c_str(), s.plant.c_str(), s.transport.c_str(),
             s.scalar.c_str());
  print_line(os,
             "  path %.4g m in %.4g s, hold %.4g s; simulated %.3f s (%lld cycles) in %.2f s wall (%.0fx real time)",
             s.path_length_m, s.duration_s, s.hold_s, s.simulated_s, static_cast<long long>(s.cycles), s.wall_s,
             s.wall_s > 0.0 ? s.simulated_s / s.wall_s : 0.0);
  print_line(os, "  base deflection   peak %.4e m   rms %.4e m", s.peak_base_deflection_m, s.rms_base_deflection_m);
  print_line(os, "  base accel        peak %.4e m/s^2", s.peak_base_accel_m_s2);
  if (s.t_in_s) {
    if (s.t_out_s)
      print_line(os, "  neighbourhood     t_in %.3f s  t_out %.3f s  (%zu interval(s))", *s.t_in_s, *s.t_out_s,
                 s.neighbourhood.size());
    else
      print_line(os, "  neighbourhood     t_in %.3f s  never left  (%zu interval(s))", *s.t_in_s,
                 s.neighbourhood.size());
  } else {
    print_line(os, "  neighbourhood     never entered");
  }
  print_line(os, "  det A sign changes %d  -> %s", s.det_a_sign_changes,
             s.crossed_cleanly() ? "crossed cleanly" : (s.det_a_sign_changes == 0 ? "not crossed" : "not clean"));
  if (!s.fold_anticipation.empty()) {
    const std::string gains = fold_gains_text(s);
    print_line(os, "  fold plan         c = [%s] (%zu fold(s))  -> %s", gains.c_str(), s.fold_anticipation.size() - 1,
               s.crossed_every_fold_cleanly() ? "every fold crossed cleanly" : "not every fold crossed cleanly");
  }
  print_line(os, "  tip               max |y error| %.3e m   final error %.3e m", s.max_tip_y_error_m,
             s.final_tip_error_m);
  print_line(os, "  peak torque       %.4f %.4f %.4f Nm", s.peak_torque_Nm[0], s.peak_torque_Nm[1],
             s.peak_torque_Nm[2]);
  print_line(os, "  peak torque rate  %.3f %.3f %.3f Nm/s", s.peak_torque_rate_Nm_s[0], s.peak_torque_rate_Nm_s[1],
             s.peak_torque_rate_Nm_s[2]);
  print_line(os, "  motion time       %.3f s   final CoM speed %.3e m/s", s.motion_time_s, s.final_com_speed_m_s);
  if (s.fault)
    print_line(os, "  FAULT at t = %.3f s: %s", s.fault_time_s.value_or(-1.0), s.fault->c_str());
  else
    print_line(os, "  fault             none");
}

namespace {

/// printf into a string (the attribute checks every caller's literal format).
[[gnu::format(printf, 1, 2)]] std::string text(const char* fmt, ...) {
  char buf[256];
  std::va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}
/// "%.3f" of a time, "-" when there is none.
std::string time_text(const std::optional<double>& t_s) { return t_s ? text("%.3f", *t_s) : std::string("-"); }

/// The peak torques in mNm, "%.1f" each, joined by sep.
std::string torques_mNm(const Summary& s, const char* sep) {
  std::string t;
  for (std::size_t i = 0; i < s.peak_torque_Nm.size(); ++i) {
    if (i > 0) t += sep;
    t += text("%.1f", s.peak_torque_Nm[i] * 1e3);
  }
  return t;
}

/// The method column of docs/results.md: the shipped Fig. 7 variants by name.
std::string method_text(const std::string& scenario) {
  if (scenario == "fig7-com") return "extension (c = 0.3)";
  if (scenario == "fig7-anticipate") return "extension (c = 1)";
  return "paper's method";
}

template <class T> T field(const nlohmann::json& j, const char* name) {
  if (!j.contains(name)) throw std::runtime_error(std::string("summary.json: no field '") + name + "'");
  try {
    return j.at(name).get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("summary.json: field '") + name + "': " + e.what());
  }
}
std::optional<double> opt_field(const nlohmann::json& j, const char* name) {
  if (!j.contains(name) || j.at(name).is_null()) return std::nullopt;
  return field<double>(j, name);
}

}  // namespace

Summary summary_from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw std::runtime_error("summary.json: not a JSON object");
  Summary s;
  s.scenario = field<std::string>(j, "scenario");
  s.profile = field<std::string>(j, "profile");
  s.strategy = field<std::string>(j, "strategy");
  s.plant = field<std::string>(j, "plant");
  s.transport = field<std::string>(j, "transport");
  s.scalar = field<std::string>(j, "scalar");
  s.duration_s = field<double>(j, "duration_s");
  s.path_length_m = field<double>(j, "path_length_m");
  s.hold_s = field<double>(j, "hold_s");
  s.simulated_s = field<double>(j, "simulated_s");
  s.cycles = field<std::int64_t>(j, "cycles");
  s.wall_s = field<double>(j, "wall_s");
  s.peak_base_deflection_m = field<double>(j, "peak_base_deflection_m");
  s.rms_base_deflection_m = field<double>(j, "rms_base_deflection_m");
  s.peak_base_accel_m_s2 = field<double>(j, "peak_base_accel_m_s2");
  s.t_in_s = opt_field(j, "t_in_s");
  s.t_out_s = opt_field(j, "t_out_s");
  for (const auto& iv : field<nlohmann::json>(j, "neighbourhood_intervals")) {
    Interval i;
    i.t_in_s = field<double>(iv, "t_in_s");
    i.t_out_s = opt_field(iv, "t_out_s").value_or(-1.0);
    s.neighbourhood.push_back(i);
  }
  s.det_a_sign_changes = field<int>(j, "det_a_sign_changes");
  s.max_tip_y_error_m = field<double>(j, "max_tip_y_error_m");
  s.final_tip_error_m = field<double>(j, "final_tip_error_m");
  s.peak_torque_Nm = field<Joint3>(j, "peak_torque_Nm");
  s.peak_torque_rate_Nm_s = field<Joint3>(j, "peak_torque_rate_Nm_s");
  s.motion_time_s = field<double>(j, "motion_time_s");
  s.final_com_speed_m_s = field<double>(j, "final_com_speed_m_s");
  if (j.contains("fold_anticipation")) {  // written only with a fold plan, with these
    s.fold_anticipation = field<std::vector<double>>(j, "fold_anticipation");
    const auto per = field<std::vector<int>>(j, "sign_changes_per_neighbourhood");
    if (per.size() != s.neighbourhood.size()) {
      throw std::runtime_error("summary.json: sign_changes_per_neighbourhood does not match neighbourhood_intervals");
    }
    for (std::size_t i = 0; i < per.size(); ++i) s.neighbourhood[i].sign_changes = per[i];
    s.sign_changes_outside = field<int>(j, "sign_changes_outside");
  }
  if (j.contains("fault") && !j.at("fault").is_null()) s.fault = field<std::string>(j, "fault");
  s.fault_time_s = opt_field(j, "fault_time_s");
  return s;
}

void print_summary_rows(std::ostream& os, const Summary& s) {
  const std::vector<std::pair<std::string, std::string>> rows = {
      {"scenario / profile", s.scenario + " / " + s.profile + " (" + s.strategy + ")"},
      {"plant", s.plant},
      {"peak base deflection", text("%.2f um", s.peak_base_deflection_m * 1e6)},
      {"RMS base deflection", text("%.2f um", s.rms_base_deflection_m * 1e6)},
      {"neighbourhood [t_in, t_out]", text("[%s, %s] s", time_text(s.t_in_s).c_str(), time_text(s.t_out_s).c_str())},
      {"det A sign changes", std::to_string(s.det_a_sign_changes)},
      {"max tip y error", text("%.1f nm", s.max_tip_y_error_m * 1e9)},
      {"final tip error", text("%.1f nm", s.final_tip_error_m * 1e9)},
      {"peak torque", torques_mNm(s, " / ") + " mNm"},
      {"motion time", text("%.2f s", s.motion_time_s)},
      {"fault", s.fault.value_or("").empty() ? std::string("none") : *s.fault},
  };
  std::size_t w = 0;
  for (const auto& r : rows) w = std::max(w, r.first.size());
  os << '\n';
  for (const auto& [k, v] : rows) os << "  " << k << std::string(w - k.size(), ' ') << "  " << v << '\n';
}

void print_summary_markdown(std::ostream& os, const std::vector<Summary>& runs) {
  os << "| run | method | profile | peak defl. [um] | RMS defl. [um] | peak base acc. [m/s^2] | t_in [s] | t_out [s] | "
        "det A sign changes | max tip y err. [nm] | final tip err. [nm] | peak torque [mNm] | motion time [s] | fault "
        "|\n"
     << "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---|\n";
  for (const Summary& s : runs) {
    const std::string fault = s.fault.value_or("");
    os << "| " << s.scenario << " | " << method_text(s.scenario) << " | " << s.profile << " | "
       << text("%.2f", s.peak_base_deflection_m * 1e6) << " | " << text("%.2f", s.rms_base_deflection_m * 1e6) << " | "
       << text("%.2e", s.peak_base_accel_m_s2) << " | " << time_text(s.t_in_s) << " | " << time_text(s.t_out_s) << " | "
       << s.det_a_sign_changes << " | " << text("%.1f", s.max_tip_y_error_m * 1e9) << " | "
       << text("%.1g", s.final_tip_error_m * 1e9) << " | " << torques_mNm(s, "/") << " | "
       << text("%.2f", s.motion_time_s) << " | " << (fault.empty() ? "-" : fault) << " |\n";
  }
}

void open_timeseries(const std::string& dir, OutputFile& f) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create output directory '" + dir + "': " + ec.message());
  if (std::string e = f.open((std::filesystem::path(dir) / "timeseries.csv").string()); !e.empty()) {
    throw std::runtime_error(e);
  }
}

void write_outputs(const std::string& dir, const RunResult& r, OutputFile* streamed) {
  // Both under temporary names first, renamed at the end, summary.json last: a
  // summary.json always belongs to the timeseries.csv beside it (output_file.hpp).
  OutputFile own_csv;
  OutputFile* csv = streamed;
  if (csv == nullptr) {
    open_timeseries(dir, own_csv);
    csv = &own_csv;
    write_csv(csv->stream(), r.samples);
  }
  OutputFile js;
  if (std::string e = js.open((std::filesystem::path(dir) / "summary.json").string()); !e.empty()) {
    throw std::runtime_error(e);
  }
  js.stream() << std::setw(2) << summary_json(r.summary) << '\n';
  for (OutputFile* f : {csv, &js}) {
    if (std::string e = f->commit(); !e.empty()) throw std::runtime_error(e);
  }
}

std::string fold_gains_text(const Summary& s) {
  std::string t;
  char buf[32];
  for (double c : s.fold_anticipation) {
    std::snprintf(buf, sizeof buf, "%.4g", c);
    if (!t.empty()) t += ", ";
    t += buf;
  }
  return t;
}

std::string run_plot_script(const std::string& dir) {
  const std::string python = "/usr/bin/python3";
  const std::string script = FLEXARM_SIM_PLOT_SCRIPT;
  if (::access(python.c_str(), X_OK) != 0) {
    return "plot skipped: " + python + " not found (apt-get install python3 python3-matplotlib)";
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(script, ec)) return "plot skipped: " + script + " not found";
  // Figures of an earlier run in dir are stale now (timeseries.csv was replaced): removed,
  // so that only figures this run wrote are counted below.
  std::vector<std::filesystem::path> stale;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (is_figure(e.path())) stale.push_back(e.path());
  }
  for (const auto& p : stale) std::filesystem::remove(p, ec);
  // "--": a directory named like an option (--out=--help) is still the run directory.
  const std::string cmd = shell_quote(python) + " " + shell_quote(script) + " -- " + shell_quote(dir);
  const int rc = std::system(cmd.c_str());
  if (rc == -1) return "plot skipped: could not start " + python;
  if (WIFEXITED(rc)) {
    const int code = WEXITSTATUS(rc);
    if (code == 0) {
      for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
        if (is_figure(e.path())) return {};
      }
      return "plot failed: plot_run.py wrote no fig_*.png into " + dir;
    }
    if (code == 3) return "plot skipped: python3-matplotlib is not installed (apt-get install python3-matplotlib)";
    return "plot failed: plot_run.py exited with status " + std::to_string(code);
  }
  return "plot failed: plot_run.py was terminated";
}

}  // namespace flexarm::sim
