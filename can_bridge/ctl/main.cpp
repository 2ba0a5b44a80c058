// flexarm-ctl: the firmware's 1 kHz cycle (fw::Cycle<double>, fw::Startup) on a SocketCAN
// interface, against real drives or flexarm-plant. docs/hil.md "Controller side".
//   flexarm-ctl [SCENARIO] [--if vcan0] [--mode lockstep|realtime] [--profile robust|paper]
//               [--set NAME=VALUE]... [--out DIR] [--timeout-ms N] [-q]
// Exit status: 0 run completed and drives disabled; 1 run-time error (interface, start-up,
// output files); 2 bad command line / configuration; 3 fault (safe state reached, logs
// kept); 128+N after signal N (safe state first).
#include <CLI/CLI.hpp>
#include <poll.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexarm/can_bridge/socketcan_port.hpp"
#include "flexarm/fw/cycle.hpp"
#include "flexarm/fw/startup.hpp"
#include "flexarm/sim/config.hpp"
#include "flexarm/sim/recorder.hpp"
#include "flexarm/sim/run.hpp"

namespace {

using namespace flexarm;

volatile std::sig_atomic_t g_signal = 0;
void on_signal(int s) { g_signal = s; }

std::uint64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
}

class MonotonicClock final : public hal::Clock {
 public:
  [[nodiscard]] std::uint64_t now_ns() const override { return mono_ns(); }
};

/// Records every frame sent and received in candump -l format; in lock-step it also
/// restamps received frames with the simulated clock (one time base for the monitors).
class LoggingPort final : public hal::CanPort {
 public:
  LoggingPort(hal::CanPort& inner, std::string ifname, const hal::Clock* restamp)
      : inner_(inner), ifname_(std::move(ifname)), restamp_(restamp) {}
  bool open_log(const std::string& path) {
    log_.open(path);
    return static_cast<bool>(log_);
  }
  std::size_t send(std::span<const hal::CanFrame> frames) override {
    const std::size_t n = inner_.send(frames);
    for (std::size_t i = 0; i < n; ++i) write(frames[i]);
    return n;
  }
  std::size_t receive(std::span<hal::RxFrame> out) override {
    const std::size_t n = inner_.receive(out);
    for (std::size_t i = 0; i < n; ++i) {
      write(out[i].frame);
      if (restamp_ != nullptr) out[i].t_ns = restamp_->now_ns();
    }
    return n;
  }
  [[nodiscard]] hal::CanBusState bus_state() const override { return inner_.bus_state(); }
  [[nodiscard]] hal::CanPortCounters counters() const override { return inner_.counters(); }
  void flush() { log_.flush(); }

 private:
  void write(const hal::CanFrame& f) {
    if (!log_) return;
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    char buf[256];
    int n = std::snprintf(buf, sizeof buf, "(%010lld.%06ld) %s %03X#", static_cast<long long>(ts.tv_sec),
                          ts.tv_nsec / 1000, ifname_.c_str(), f.id & 0x7FFu);
    std::string line(buf, static_cast<std::size_t>(n));
    if (f.rtr) {
      line += 'R';
    } else {
      if (f.fd) line += "#0";
      for (std::size_t i = 0; i < f.len && i < f.data.size(); ++i) {
        std::snprintf(buf, sizeof buf, "%02X", f.data[i]);
        line += buf;
      }
    }
    log_ << line << '\n';
  }
  hal::CanPort& inner_;
  std::string ifname_;
  const hal::Clock* restamp_;
  std::ofstream log_;
};

/// Blocks until the socket is readable or abs_deadline (CLOCK_MONOTONIC) passes.
bool wait_fd(int fd, std::uint64_t rel_ns) {
  pollfd p{fd, POLLIN, 0};
  timespec ts{static_cast<time_t>(rel_ns / 1000000000ULL), static_cast<long>(rel_ns % 1000000000ULL)};
  return ppoll(&p, 1, &ts, nullptr) > 0;
}

void sleep_until(std::uint64_t abs_ns) {
  timespec ts{static_cast<time_t>(abs_ns / 1000000000ULL), static_cast<long>(abs_ns % 1000000000ULL)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    if (g_signal != 0) return;
  }
}

std::string realtime_setup() {
  std::string warn;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) warn += std::string("mlockall failed (") + std::strerror(errno) + ")";
  sched_param sp{};
  sp.sched_priority = 80;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    if (!warn.empty()) warn += "; ";
    warn += std::string("SCHED_FIFO priority 80 refused (") + std::strerror(errno) + ")";
  }
  return warn;
}

std::uint64_t percentile(std::vector<std::uint64_t> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

std::string fault_text(const fw::CycleFault& f) {
  std::string s = fw::fault_cause_message(f.cause);
  if (f.node != 0) s = "node " + std::to_string(f.node) + ": " + s;
  if (f.cause == fw::FaultCause::kControlLaw) s += std::string(" (") + fw::fault_message(f.law) + ")";
  if (f.cause == fw::FaultCause::kEmcy) {
    char b[32];
    std::snprintf(b, sizeof b, " code 0x%04X", f.emcy_code);
    s += b;
  }
  return s;
}

std::string startup_text(const fw::StartupError& e) {
  char b[160];
  std::snprintf(b, sizeof b, "node %u: %s: %s", e.node, fw::step_name(e.step), fw::step_error_name(e.error));
  std::string s = b;
  if (e.error == fw::StepError::kSdoAbort || e.error == fw::StepError::kSdoTimeout) {
    std::snprintf(b, sizeof b, " (abort code 0x%08X)", e.abort_code);
    s += b;
  }
  if (e.error == fw::StepError::kMismatch) {
    std::snprintf(b, sizeof b, " (0x%04X:%02X wrote %u, read %u)", e.index, e.sub, e.value, e.readback);
    s += b;
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm-ctl: the flexarm firmware cycle on a SocketCAN interface"};
  const char* env_if = std::getenv("FLEXARM_CAN_IF");
  std::string ifname = env_if != nullptr ? env_if : "";
  std::string mode = "lockstep";
  std::string profile = "robust";
  std::string scenario_arg;
  std::vector<std::string> sets;
  std::string out_dir;
  int timeout_ms = 5000;
  bool quiet = false;
  app.add_option("scenario", scenario_arg, "Scenario TOML file or shipped name (fig3, fig4, fig6, fig7)");
  app.add_option("--if", ifname, "CAN interface (default $FLEXARM_CAN_IF)");
  app.add_option("--mode", mode, "lockstep: cycle as fast as the plant answers, simulated time = cycle x 1 ms; "
                                 "realtime: 1 kHz on CLOCK_MONOTONIC")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--profile", profile, "Base controller parameters")
      ->check(CLI::IsMember({"robust", "paper"}))
      ->capture_default_str();
  app.add_option("--set", sets, "Override NAME=VALUE (repeatable), as flexarm-sim --set");
  app.add_option("--out", out_dir, "Output directory (default out/ctl-<scenario>-<profile>)");
  app.add_option("--timeout-ms", timeout_ms, "Lock-step: wall-clock wait for the plant's feedback before the "
                                             "fault 'plant not answering'")
      ->check(CLI::Range(1, 600000))
      ->capture_default_str();
  app.add_flag("-q,--quiet", quiet, "No summary on stdout");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  sim::SimConfig cfg;
  try {
    cfg = sim::make_config(sim::parse_profile(profile));
    if (!scenario_arg.empty()) sim::apply_toml_file(cfg, sim::resolve_scenario_path(scenario_arg));
    for (const std::string& s : sets) sim::apply_set(cfg, s);
  } catch (const sim::ConfigError& e) {
    std::fprintf(stderr, "flexarm-ctl: error: %s\n", e.what());
    return 2;
  }
  if (ifname.empty()) {
    std::fprintf(stderr, "flexarm-ctl: error: no CAN interface: pass --if NAME or set FLEXARM_CAN_IF\n");
    return 2;
  }
  const bool lockstep = mode == "lockstep";
  if (out_dir.empty()) out_dir = "out/ctl-" + cfg.scenario_name + "-" + profile;
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "flexarm-ctl: error: cannot create %s: %s\n", out_dir.c_str(), ec.message().c_str());
    return 1;
  }

  const std::string rt_warn = realtime_setup();
  if (!rt_warn.empty()) {
    std::fprintf(stderr, "flexarm-ctl: warning: %s; running without real-time guarantees%s\n", rt_warn.c_str(),
                 lockstep ? " (harmless in lock-step)" : "");
  }

  auto opened = can_bridge::SocketCanPort::open(ifname.c_str());
  if (!opened) {
    std::fprintf(stderr, "flexarm-ctl: error: %s\n", opened.error.c_str());
    return 1;
  }
  can_bridge::SocketCanPort& sock = *opened.port;
  MonotonicClock mono;
  hal::ManualClock simclock;
  const hal::Clock& clock = lockstep ? static_cast<const hal::Clock&>(simclock) : mono;
  LoggingPort port(sock, ifname, lockstep ? &simclock : nullptr);
  if (!port.open_log(out_dir + "/candump.log")) {
    std::fprintf(stderr, "flexarm-ctl: error: cannot write %s/candump.log\n", out_dir.c_str());
    return 1;
  }

  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  fw::CycleConfig<double> cc{};
  cc.arm = cfg.arm;
  cc.control = cfg.control;
  cc.scenario = cfg.scenario;
  fw::StartupParams sp{};
  if (lockstep) {
    // The plant runs its monitors on its own (wall or step) clock and UML makes every
    // syscall ~40 us: generous deadlines so that slowness is never a fault; a silent
    // plant is caught by --timeout-ms instead.
    sp.heartbeat_consumer_ms = 60000;
    sp.rpdo_deadline_ms = 10000;
    cc.feedback_deadline_ns = 3 * hal::canopen::kNsPerMs;  // simulated time: exact
  }
  auto cycle = std::make_unique<fw::Cycle<double>>(port, clock, cc);
  auto& master = cycle->master();
  if (lockstep) master.set_heartbeat_timeout_ns(60ULL * 1000000000ULL);

  const std::uint64_t wall0 = mono_ns();
  auto sim_follow_wall = [&]() { simclock.set_ns(std::max(simclock.now_ns(), mono_ns() - wall0)); };

  // ---------------------------------------------------------------- start-up
  fw::Startup startup(master, sp);
  if (!quiet) std::fprintf(stderr, "flexarm-ctl: %s, %s, scenario %s: waiting for nodes 1-4\n", ifname.c_str(), mode.c_str(), cfg.scenario_name.c_str());
  fw::Startup::Status ss = fw::Startup::Status::kBusy;
  while (ss == fw::Startup::Status::kBusy && g_signal == 0) {
    wait_fd(sock.native_handle(), 1000000);
    if (lockstep) sim_follow_wall();
    master.send_heartbeat(clock.now_ns());  // boot-up, then heartbeats; SYNC starts with the cycle
    master.receive();
    ss = startup.poll(clock.now_ns());
  }
  if (ss != fw::Startup::Status::kDone) {
    port.flush();
    if (g_signal != 0) return 128 + g_signal;
    std::fprintf(stderr, "flexarm-ctl: start-up failed: %s\n", startup_text(startup.error()).c_str());
    return 1;
  }
  (void)ss;

  // ---------------------------------------------------------------- cycles
  std::uint64_t t = lockstep ? ((simclock.now_ns() / cc.period_ns) + 1) * cc.period_ns
                             : ((mono_ns() / cc.period_ns) + 2) * cc.period_ns;
  cycle->enable();
  std::vector<sim::Sample> samples;
  std::vector<std::uint64_t> latency;
  sim::RunResult res;
  sim::Summary& s = res.summary;
  s.scenario = cfg.scenario_name;
  s.profile = profile;
  s.strategy = std::string(sim::strategy_name(cfg.scenario.strategy));
  s.plant = "CAN " + ifname + " (flexarm-ctl " + mode + ")";
  s.transport = "can";
  s.duration_s = cfg.scenario.duration_s;
  s.path_length_m = cfg.scenario.path_length_m;
  s.hold_s = cfg.hold_s;
  {
    fw::ControlParams<double> cp = cfg.control;
    fw::visit_params(cp, [&](const char* name, double& v, double, double, const char*) { s.parameters.emplace_back(name, v); });
    fw::visit_enum_params(cp, [&](const char* name, int& v, int, int, const char*) { s.parameters.emplace_back(name, static_cast<double>(v)); });
  }
  double sum_sq = 0;
  int prev_sign = 0;
  fw::Mode prev_mode = fw::Mode::kVibrationSuppression;
  sim::Joint3 prev_tau{};
  sim::Sample last{};
  std::uint64_t safe_cycles = 0;
  bool plant_timeout = false;
  fw::Vec2<double> path_end = fw::Vec2<double>::Zero();
  double path_y = 0;

  for (;;) {
    if (g_signal != 0 && !cycle->faulted()) cycle->external_fault(fw::FaultCause::kStopRequested);
    if (!lockstep) sleep_until(t);
    else simclock.set_ns(t);
    const std::uint64_t w_sync = mono_ns();
    const bool safe = cycle->phase() == fw::CyclePhase::kSafe;
    const auto wait_ns = static_cast<std::uint64_t>(safe ? 50 : timeout_ms) * 1000000ULL;
    bool timed_out = false;
    const auto& rep = cycle->run_once(t, [&](std::uint64_t deadline) {
      if (lockstep) {
        if (!wait_fd(sock.native_handle(), wait_ns)) {
          timed_out = true;
          return false;
        }
        return true;
      }
      const std::uint64_t now = mono_ns();
      if (now >= deadline) return false;
      wait_fd(sock.native_handle(), deadline - now);
      return true;
    });
    latency.push_back(mono_ns() - w_sync);
    if (timed_out && !cycle->faulted() && cycle->phase() != fw::CyclePhase::kStopped) {
      plant_timeout = true;
      cycle->external_fault(fw::FaultCause::kPlantNotAnswering);
    }
    if (rep.law_ran) {
      const auto& st = cycle->controller();
      if (cycle->run_cycles() == 1) {
        path_end = st.path.start_m + st.path.length_m * st.path.direction;
        path_y = st.path.start_m.y();
      }
      const auto& m = rep.meas;
      const fw::ModelTerms<double> mt = fw::compute_model(cfg.arm, m.q_rad, m.qd_rad_s);
      sim::Sample x{};
      x.t_s = rep.t_s;
      x.com_vx_m_s = mt.coupling_momentum_Ns / mt.m_tot;
      x.com_vx_abs_m_s = m.base_velocity_m_s + x.com_vx_m_s;
      x.base_x_m = m.base_deflection_m;
      x.base_v_m_s = m.base_velocity_m_s;
      x.base_a_m_s2 = m.base_accel_m_s2;
      x.det_a = mt.det_a;
      x.beta = rep.out.beta;
      for (std::size_t i = 0; i < 3; ++i) {
        const int j = static_cast<int>(i);
        x.q_rad[i] = m.q_rad[j];
        x.qd_rad_s[i] = m.qd_rad_s[j];
        x.tau_Nm[i] = rep.out.tau_Nm[j];
        x.tau_applied_Nm[i] = prev_tau[i];
      }
      const fw::Vec2<double> tip = mt.tip_m + fw::Vec2<double>(m.base_deflection_m, 0.0);
      const fw::Vec2<double> tip_v = mt.je * m.qd_rad_s + fw::Vec2<double>(m.base_velocity_m_s, 0.0);
      x.tip_x_m = tip.x();
      x.tip_y_m = tip.y();
      x.tip_y_error_m = tip.y() - path_y;
      x.tip_vx_m_s = tip_v.x();
      x.s = rep.out.mode == fw::Mode::kFault ? last.s : rep.out.s;
      x.mode = static_cast<int>(rep.out.mode);
      x.flags = st.flags;
      s.peak_base_deflection_m = std::max(s.peak_base_deflection_m, std::abs(x.base_x_m));
      s.peak_base_accel_m_s2 = std::max(s.peak_base_accel_m_s2, std::abs(x.base_a_m_s2));
      sum_sq += x.base_x_m * x.base_x_m;
      s.max_tip_y_error_m = std::max(s.max_tip_y_error_m, std::abs(x.tip_y_error_m));
      const int sg = x.det_a > 0 ? 1 : (x.det_a < 0 ? -1 : 0);
      if (sg != 0) {
        if (prev_sign != 0 && sg != prev_sign) ++s.det_a_sign_changes;
        prev_sign = sg;
      }
      if (rep.out.mode == fw::Mode::kNeighbourhood && prev_mode != fw::Mode::kNeighbourhood) {
        s.neighbourhood.push_back({x.t_s, -1.0});
      } else if (rep.out.mode == fw::Mode::kVibrationSuppression && prev_mode == fw::Mode::kNeighbourhood &&
                 !s.neighbourhood.empty()) {
        s.neighbourhood.back().t_out_s = x.t_s;
      }
      prev_mode = rep.out.mode;
      if (rep.out.mode != fw::Mode::kFault) {
        for (std::size_t i = 0; i < 3; ++i) {
          s.peak_torque_Nm[i] = std::max(s.peak_torque_Nm[i], std::abs(x.tau_Nm[i]));
          if (s.cycles > 0) {
            s.peak_torque_rate_Nm_s[i] = std::max(s.peak_torque_rate_Nm_s[i], std::abs(x.tau_Nm[i] - prev_tau[i]) / 1e-3);
          }
        }
        prev_tau = x.tau_Nm;
      }
      ++s.cycles;
      last = x;
      samples.push_back(x);
      const double motion_end = std::max(cfg.scenario.duration_s, st.plan.t0_s + st.plan.duration_s);
      if (x.t_s > motion_end + cfg.hold_s + 0.5e-3) cycle->request_stop();
    }
    const auto ph = cycle->phase();
    if (ph == fw::CyclePhase::kStopped) break;
    if (ph == fw::CyclePhase::kSafe) {
      ++safe_cycles;
      // Keep zero torque + quick stop going until the drives confirm (or 100 cycles).
      if (cycle->drives_safe() && safe_cycles >= 10) break;
      if (safe_cycles >= 100 || (plant_timeout && safe_cycles >= 3)) break;
    }
    t = cycle->next_start_ns();
  }
  master.nmt(hal::canopen::NmtCommand::kEnterPreOperational, 0);
  port.flush();

  // ---------------------------------------------------------------- outputs
  const double n = static_cast<double>(std::max<std::int64_t>(s.cycles, 1));
  s.rms_base_deflection_m = std::sqrt(sum_sq / n);
  s.simulated_s = last.t_s;
  if (!s.neighbourhood.empty()) {
    s.t_in_s = s.neighbourhood.front().t_in_s;
    if (s.neighbourhood.front().t_out_s >= 0.0) s.t_out_s = s.neighbourhood.front().t_out_s;
  }
  s.final_tip_error_m = std::hypot(last.tip_x_m - path_end.x(), last.tip_y_m - path_end.y());
  s.final_com_speed_m_s = last.com_vx_m_s;
  s.motion_time_s = cycle->controller().plan.t0_s + cycle->controller().plan.duration_s;
  s.wall_s = static_cast<double>(mono_ns() - wall0) * 1e-9;
  if (cycle->faulted()) {
    s.fault = fault_text(cycle->fault());
    s.fault_time_s = static_cast<double>(cycle->fault().t_ns - cycle->run_t0_ns()) * 1e-9;
  }
  res.samples = std::move(samples);
  int rc = 0;
  try {
    sim::write_outputs(out_dir, res);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-ctl: error: %s\n", e.what());
    rc = 1;
  }
  const std::uint64_t p50 = percentile(latency, 0.5), p99 = percentile(latency, 0.99),
                      pmax = latency.empty() ? 0 : *std::max_element(latency.begin(), latency.end());
  {
    nlohmann::json j;
    j["interface"] = ifname;
    j["mode"] = mode;
    j["cycles"] = cycle->cycles();
    j["run_cycles"] = cycle->run_cycles();
    j["overruns"] = cycle->overruns();
    j["skipped_slots"] = cycle->skipped_slots();
    j["incomplete_cycles"] = cycle->incomplete_cycles();
    j["sync_to_command_us"] = {{"p50", static_cast<double>(p50) * 1e-3},
                               {"p99", static_cast<double>(p99) * 1e-3},
                               {"max", static_cast<double>(pmax) * 1e-3}};
    j["fault"] = cycle->faulted() ? nlohmann::json(fault_text(cycle->fault())) : nlohmann::json(nullptr);
    j["fault_node"] = cycle->fault().node;
    j["rt_warning"] = rt_warn;
    std::ofstream f(out_dir + "/ctl.json");
    f << j.dump(2) << '\n';
  }
  if (!quiet) sim::print_summary(std::cout, res.summary);
  std::printf("flexarm-ctl: %" PRIu64 " cycles (%" PRIu64 " running), %" PRIu64 " overruns, %" PRIu64
              " incomplete; SYNC-to-command latency p50 %.1f us, p99 %.1f us, max %.1f us (CLOCK_MONOTONIC)\n",
              cycle->cycles(), cycle->run_cycles(), cycle->overruns(), cycle->incomplete_cycles(),
              static_cast<double>(p50) * 1e-3, static_cast<double>(p99) * 1e-3, static_cast<double>(pmax) * 1e-3);
  if (g_signal != 0) {
    std::fprintf(stderr, "flexarm-ctl: stopped by signal %d: safe state (zero torque, quick stop)\n", static_cast<int>(g_signal));
    return 128 + g_signal;
  }
  if (cycle->faulted()) {
    std::fprintf(stderr, "flexarm-ctl: FAULT: %s; safe state: zero torque, quick stop on all drives; logs in %s\n",
                 fault_text(cycle->fault()).c_str(), out_dir.c_str());
    return 3;
  }
  return rc;
}
