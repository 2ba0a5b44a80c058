// flexarm-ctl: the firmware's 1 kHz cycle (fw::Cycle<double|float>, fw::Startup) on a SocketCAN
// interface, against real drives or flexarm-plant. docs/hil.md "Controller side". The loop
// itself is flexarm_ctl_loop (ctl_loop.hpp); this file is the SocketCAN platform, the
// candump log, real-time set-up, signals and the output files.
//   flexarm-ctl [SCENARIO] [--if vcan0] [--mode lockstep|realtime] [--profile robust|paper]
//               [--scalar double|float|fixed] [--set NAME=VALUE]... [--out DIR] [--timeout-ms N] [-q]
// Exit status: 0 run completed and drives disabled; 1 run-time error (interface, start-up,
// output files); 2 bad command line / configuration; 3 fault (safe state confirmed by every
// drive, logs kept); 4 fault, safe state NOT confirmed by every drive (ctl.json
// "safe_state" says which); 128+N after signal N (safe state first).
#include <CLI/CLI.hpp>
#include <grp.h>
#include <linux/capability.h>
#include <fcntl.h>
#include <poll.h>
#include <pwd.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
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
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "flexarm/can_bridge/filter_drop_counter.hpp"
#include "flexarm/can_bridge/monotonic_clock.hpp"
#include "flexarm/can_bridge/socketcan_port.hpp"
#include "flexarm/ctl/ctl_loop.hpp"
#include "flexarm/hal/cia402.hpp"
#include "flexarm/sim/config.hpp"
#include "flexarm/sim/output_file.hpp"
#include "flexarm/sim/recorder.hpp"

namespace {

using namespace flexarm;

volatile std::sig_atomic_t g_signal = 0;
void on_signal(int s) { g_signal = s; }

/// Records every frame sent and received in candump -l format (CLOCK_REALTIME stamps).
/// No system call per frame: received frames carry their kernel stamp, sent ones the
/// newest time the platform knows (the slot it woke for, a receive stamp, its clock
/// read), mapped to CLOCK_REALTIME with the port's offset. The lines are written with one
/// write() per command batch (and at exit): once per cycle, so a killed controller's log
/// lacks at most the SYNC of the cycle it was killed in.
class LoggingPort final : public hal::CanPort {
 public:
  LoggingPort(can_bridge::SocketCanPort& inner, std::string ifname) : inner_(inner), ifname_(std::move(ifname)) {}
  ~LoggingPort() override {
    flush();
    if (fd_ >= 0) ::close(fd_);
  }
  LoggingPort(const LoggingPort&) = delete;
  LoggingPort& operator=(const LoggingPort&) = delete;
  LoggingPort(LoggingPort&&) = delete;
  LoggingPort& operator=(LoggingPort&&) = delete;
  /// Empty on success, else the error. A live log: under its own name while it grows
  /// (tests/hil/fault_injection.sh reads it), never through a symbolic link (O_NOFOLLOW).
  std::string open_log(const std::string& path) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd_ < 0) {
      return "cannot write " + path + ": " + std::strerror(errno) +
             (errno == ELOOP ? " (a symbolic link: refused)" : "");
    }
    buf_.reserve(kFlushBytes * 2);
    return {};
  }
  /// Writes what is buffered and closes the log; the write error, if there was one.
  std::string close_log() {
    flush();
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    return write_error_ ? std::string("writing candump.log failed (see above)") : std::string();
  }
  std::size_t send(std::span<const hal::CanFrame> frames) override {
    const std::size_t n = inner_.send(frames);
    bool commands = false;
    for (std::size_t i = 0; i < n; ++i) {
      write(frames[i], now_ns_);
      commands = commands || (frames[i].id != hal::canopen::cob::kSync && frames[i].id != 0x77F);
    }
    // Everything but SYNC + heartbeat (commands, NMT, SDO): the cycle's frames are out.
    if (commands || buf_.size() >= kFlushBytes) flush();
    return n;
  }
  std::size_t receive(std::span<hal::RxFrame> out) override {
    const std::size_t n = inner_.receive(out);
    for (std::size_t i = 0; i < n; ++i) {
      write(out[i].frame, out[i].t_ns);
      now_ns_ = std::max(now_ns_, out[i].t_ns);
    }
    return n;
  }
  [[nodiscard]] hal::CanBusState bus_state() override { return inner_.bus_state(); }
  [[nodiscard]] hal::CanPortCounters counters() const override { return inner_.counters(); }
  /// The platform's newest known time (CLOCK_MONOTONIC): stamps the frames sent next.
  void at_least(std::uint64_t mono_ns) { now_ns_ = std::max(now_ns_, mono_ns); }
  void flush() {
    std::size_t off = 0;
    while (fd_ >= 0 && off < buf_.size()) {
      ++writes_;
      const ssize_t w = ::write(fd_, buf_.data() + off, buf_.size() - off);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        if (!write_error_) std::fprintf(stderr, "flexarm-ctl: error: writing candump.log: %s\n", std::strerror(errno));
        write_error_ = true;
        break;
      }
      off += static_cast<std::size_t>(w);
    }
    buf_.clear();
  }
  [[nodiscard]] std::uint64_t writes() const { return writes_; }
  [[nodiscard]] bool write_error() const { return write_error_; }

 private:
  static constexpr std::size_t kFlushBytes = 16384;
  void write(const hal::CanFrame& f, std::uint64_t mono_ns) {
    if (fd_ < 0) return;
    const std::int64_t real = static_cast<std::int64_t>(mono_ns) - inner_.realtime_to_monotonic_ns();
    const long long sec = real / 1000000000LL;
    const long usec = static_cast<long>((real % 1000000000LL) / 1000);
    char buf[256];
    int n = std::snprintf(buf, sizeof buf, "(%010lld.%06ld) %s %03X#", sec, usec, ifname_.c_str(), f.id & 0x7FFu);
    std::string& line = buf_;
    line.append(buf, static_cast<std::size_t>(n));
    if (f.rtr) {
      line += 'R';
    } else {
      if (f.fd) line += "#0";
      for (std::size_t i = 0; i < f.len && i < f.data.size(); ++i) {
        std::snprintf(buf, sizeof buf, "%02X", f.data[i]);
        line += buf;
      }
    }
    line += '\n';
  }
  can_bridge::SocketCanPort& inner_;
  std::string ifname_;
  int fd_ = -1;
  std::string buf_;
  std::uint64_t now_ns_ = 0;
  std::uint64_t writes_ = 0;
  bool write_error_ = false;
};

/// flexarm-ctl's platform: ppoll on the socket, then one recvmmsg (SocketCanPort::fetch)
/// when it is readable; clock_nanosleep, CLOCK_MONOTONIC, signals. Counts its system calls
/// and the port's and the log's (kernel_calls()).
class SocketCanPlatform final : public ctl::Platform {
 public:
  SocketCanPlatform(can_bridge::SocketCanPort& sock, LoggingPort& log) : sock_(sock), log_(log) {}
  [[nodiscard]] std::uint64_t wall_ns() const override {
    ++calls_;
    const std::uint64_t t = can_bridge::monotonic_ns();
    log_.at_least(t);
    return t;
  }
  bool wait_readable(std::uint64_t rel_ns) override {
    pollfd p{sock_.native_handle(), POLLIN, 0};
    timespec ts{static_cast<time_t>(rel_ns / 1000000000ULL), static_cast<long>(rel_ns % 1000000000ULL)};
    ++calls_;
    if (ppoll(&p, 1, &ts, nullptr) <= 0) return false;
    sock_.fetch(0);
    return true;
  }
  void sleep_until(std::uint64_t abs_ns) override {
    timespec ts{static_cast<time_t>(abs_ns / 1000000000ULL), static_cast<long>(abs_ns % 1000000000ULL)};
    ++calls_;
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      ++calls_;
      if (g_signal != 0) return;
    }
    log_.at_least(abs_ns);
  }
  [[nodiscard]] bool stop_requested() const override { return g_signal != 0; }
  [[nodiscard]] std::uint64_t kernel_calls() const override { return calls_ + sock_.kernel_calls() + log_.writes(); }

 private:
  can_bridge::SocketCanPort& sock_;
  LoggingPort& log_;
  mutable std::uint64_t calls_ = 0;
};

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

/// Capabilities real time needs (docs/hil.md "Privileges"): SCHED_FIFO (CAP_SYS_NICE) and
/// mlockall beyond RLIMIT_MEMLOCK, also for the pages MCL_FUTURE locks later
/// (CAP_IPC_LOCK).
constexpr std::array<int, 2> kRealtimeCaps{CAP_SYS_NICE, CAP_IPC_LOCK};

/// After the real-time set-up and before any file or socket is opened: with --user, run
/// as that user (its gid, its supplementary groups); in any case keep no capability but
/// kRealtimeCaps (permitted, effective; the bounding set and the others dropped), and no
/// new privileges (PR_SET_NO_NEW_PRIVS). Returns an error message, empty on success; a
/// process without privileges and without --user has nothing to drop.
std::string drop_privileges(const std::string& user) {
  const passwd* pw = nullptr;
  if (!user.empty()) {
    pw = ::getpwnam(user.c_str());
    if (pw == nullptr) return "--user " + user + ": no such user";
  }
  // The bounding set first (needs CAP_SETPCAP effective, gone after setuid).
  for (int c = 0; c <= CAP_LAST_CAP; ++c) {
    if (std::find(kRealtimeCaps.begin(), kRealtimeCaps.end(), c) == kRealtimeCaps.end()) {
      (void)::prctl(PR_CAPBSET_DROP, static_cast<unsigned long>(c), 0L, 0L, 0L);  // EPERM: unprivileged
    }
  }
  __user_cap_header_struct hdr{_LINUX_CAPABILITY_VERSION_3, 0};
  std::array<__user_cap_data_struct, _LINUX_CAPABILITY_U32S_3> have{};
  if (::syscall(SYS_capget, &hdr, have.data()) != 0) return std::string("capget: ") + std::strerror(errno);
  const bool switch_user = pw != nullptr && (pw->pw_uid != ::getuid() || pw->pw_gid != ::getgid());
  if (switch_user) {
    if (::prctl(PR_SET_KEEPCAPS, 1L, 0L, 0L, 0L) != 0 || ::initgroups(pw->pw_name, pw->pw_gid) != 0 ||
        ::setgid(pw->pw_gid) != 0 || ::setuid(pw->pw_uid) != 0) {
      return "--user " + user + ": cannot switch to it (" + std::strerror(errno) + "; only root can)";
    }
  }
  std::array<__user_cap_data_struct, _LINUX_CAPABILITY_U32S_3> keep{};
  for (const int c : kRealtimeCaps) {
    const auto word = static_cast<std::size_t>(c / 32);
    const std::uint32_t bit = 1U << (c % 32);
    if ((have[word].permitted & bit) != 0) {
      keep[word].permitted |= bit;
      keep[word].effective |= bit;
    }
  }
  if (::syscall(SYS_capset, &hdr, keep.data()) != 0) return std::string("capset: ") + std::strerror(errno);
  if (::prctl(PR_SET_NO_NEW_PRIVS, 1L, 0L, 0L, 0L) != 0) return std::string("no_new_privs: ") + std::strerror(errno);
  if (switch_user && ::setuid(0) == 0) return "--user " + user + ": uid 0 could be regained";
  return {};
}

int run(int argc, char** argv) {
  CLI::App app{"flexarm-ctl: the flexarm firmware cycle on a SocketCAN interface"};
  const char* env_if = std::getenv("FLEXARM_CAN_IF");
  std::string ifname = env_if != nullptr ? env_if : "";
  std::string mode = "lockstep";
  std::string profile = "robust";
  std::string scenario_arg;
  std::vector<std::string> sets;
  std::string out_dir;
  std::string scalar;
  int timeout_ms = 5000;
  std::string user;
  std::string deadlines = "cia";
  bool quiet = false;
  app.add_option("scenario", scenario_arg,
                 "Scenario TOML file or shipped name (fig3, fig4, fig6, fig7, fig7-com, fig7-anticipate)");
  app.add_option("--if", ifname, "CAN interface (default $FLEXARM_CAN_IF)");
  app.add_option("--mode", mode,
                 "lockstep: cycle as fast as the plant answers, simulated time = cycle x 1 ms; "
                 "realtime: 1 kHz on CLOCK_MONOTONIC")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--profile", profile, "Base controller parameters")
      ->check(CLI::IsMember({"robust", "paper"}))
      ->capture_default_str();
  app.add_option("--set", sets, "Override NAME=VALUE (repeatable), as flexarm-sim --set");
  app.add_option("--scalar", scalar,
                 "Controller scalar type: double (default), float or fixed, as flexarm-sim --scalar");
  app.add_option("--out", out_dir, "Output directory (default out/ctl-<scenario>-<profile>)");
  app.add_option("--timeout-ms", timeout_ms,
                 "Lock-step: wall-clock bound of one cycle's wait for the plant's "
                 "feedback (nothing at all: 'plant not answering', some: the silent "
                 "node's 'PDO missing'); only a dead plant reaches it")
      ->check(CLI::Range(1, 600000))
      ->capture_default_str();
  app.add_option("--user", user,
                 "Run as this user after the real-time set-up (started as root); without it, "
                 "root keeps only CAP_SYS_NICE and CAP_IPC_LOCK (docs/hil.md \"Privileges\")");
  app.add_option("--deadlines", deadlines,
                 "Deadline profile: cia (docs/can-protocol.md: heartbeat 250 ms, RPDO1 and "
                 "feedback 3 ms) or slow-host (2000 ms, 100 ms, 100 ms: only for a "
                 "host that cannot keep 1 kHz, with flexarm-plant --sync-window off)")
      ->check(CLI::IsMember({"cia", "slow-host"}))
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
    if (!scalar.empty()) cfg.scalar = sim::parse_scalar(scalar);
    for (const std::string& s : sets) sim::apply_set(cfg, s);
    sim::check_scalar_ranges(cfg);
  } catch (const sim::ConfigError& e) {
    std::fprintf(stderr, "flexarm-ctl: error: %s\n", e.what());
    return 2;
  }
  if (sim::control_period_ns(cfg) != hal::canopen::kCyclePeriod_ns) {
    // The drives' 0x1006 and flexarm-plant's physics step are the protocol's period.
    std::fprintf(stderr,
                 "flexarm-ctl: error: sim.control_period_s = %g s, but the drives (0x1006) and flexarm-plant "
                 "run at %u us; another period is for flexarm-sim only\n",
                 cfg.control_period_s, static_cast<unsigned>(hal::canopen::kCyclePeriod_us));
    return 2;
  }
  if (ifname.empty()) {
    std::fprintf(stderr, "flexarm-ctl: error: no CAN interface: pass --if NAME or set FLEXARM_CAN_IF\n");
    return 2;
  }
  const bool lockstep = mode == "lockstep";
  if (out_dir.empty()) out_dir = "out/ctl-" + cfg.scenario_name + "-" + profile;

  const std::string rt_warn = realtime_setup();
  if (!rt_warn.empty()) {
    std::fprintf(stderr, "flexarm-ctl: warning: %s; running without real-time guarantees%s\n", rt_warn.c_str(),
                 lockstep ? " (harmless in lock-step)" : "");
  }
  // Everything after this (output files, the socket, the run) without root's rights.
  if (const std::string e = drop_privileges(user); !e.empty()) {
    std::fprintf(stderr, "flexarm-ctl: error: dropping privileges: %s\n", e.c_str());
    return user.empty() ? 1 : 2;
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "flexarm-ctl: error: cannot create %s: %s\n", out_dir.c_str(), ec.message().c_str());
    return 1;
  }

  // Kernel filters: only what the nodes 1-4 send, and SYNC / NMT (which only another
  // master could send: a fault). A flood of other ids never reaches the receive queue.
  can_bridge::SocketCanOptions so;
  so.filters = {{hal::canopen::cob::kNmt, 0x7FF}, {hal::canopen::cob::kSync, 0x7FF}};
  for (std::uint32_t n = 1; n <= 4; ++n) {
    for (std::uint32_t fc : {0x080U, 0x180U, 0x280U, 0x580U, 0x700U}) so.filters.push_back({fc + n, 0x7FF});
  }
  auto opened = can_bridge::SocketCanPort::open(ifname.c_str(), so);
  if (!opened) {
    std::fprintf(stderr, "flexarm-ctl: error: %s\n", opened.error.c_str());
    return 1;
  }
  can_bridge::SocketCanPort& sock = *opened.port;
  // What the kernel filters drop is counted (ctl.json rx_filtered_frames): every id but
  // the accepted ones and the master's own (RPDO1/2, SDO requests, heartbeat 0x77F).
  std::vector<can_bridge::CanIdFilter> not_counted = so.filters;
  for (std::uint32_t n = 1; n <= 4; ++n) {
    for (std::uint32_t fc : {0x200U, 0x300U, 0x600U}) not_counted.push_back({fc + n, 0x7FF});
  }
  not_counted.push_back({hal::canopen::cob::kHeartbeat + hal::canopen::kMasterNodeId, 0x7FF});
  auto drop_counter =
      can_bridge::FilterDropCounter::open_for(sock.kernel_filtering(), ifname, not_counted, "flexarm-ctl");
  LoggingPort port(sock, ifname);
  if (const std::string e = port.open_log(out_dir + "/candump.log"); !e.empty()) {
    std::fprintf(stderr, "flexarm-ctl: error: %s\n", e.c_str());
    return 1;
  }

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  SocketCanPlatform platform(sock, port);
  ctl::LoopConfig lc;
  lc.lockstep = lockstep;
  lc.plant_timeout_ns = static_cast<std::uint64_t>(timeout_ms) * 1000000ULL;
  lc.deadlines = deadlines == "slow-host" ? ctl::kSlowHostDeadlines : ctl::kCiaDeadlines;
  lc.plant_name = "CAN " + ifname + " (flexarm-ctl " + mode + ")";
  lc.transport_name = "can";
  lc.ifname = ifname;
  if (!quiet)
    std::fprintf(stderr, "flexarm-ctl: %s, %s, scenario %s: waiting for nodes 1-4\n", ifname.c_str(), mode.c_str(),
                 cfg.scenario_name.c_str());
  ctl::LoopResult loop = ctl::run_controller(port, platform, cfg, lc);
  const std::string log_error = port.close_log();
  if (!log_error.empty()) std::fprintf(stderr, "flexarm-ctl: error: %s\n", log_error.c_str());
  if (!loop.started) {
    if (g_signal != 0) return 128 + g_signal;
    std::fprintf(stderr, "flexarm-ctl: start-up failed: %s\n", ctl::startup_text(loop.startup_error).c_str());
    return 1;
  }

  // ---------------------------------------------------------------- outputs
  const sim::RunResult& res = loop.run;
  const fw::LogHistogram& latency = loop.latency_ns;
  int rc = log_error.empty() ? 0 : 1;
  try {
    sim::write_outputs(out_dir, res);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-ctl: error: %s\n", e.what());
    rc = 1;
  }
  // Percentiles from the loop's fixed-size histograms (fw::LogHistogram: exact below
  // 64 ns / 64 calls, above that at most 1/32 below the value; max and mean exact).
  const std::uint64_t p50 = latency.percentile(0.5);
  const std::uint64_t p99 = latency.percentile(0.99);
  const std::uint64_t pmax = latency.max();
  auto us_stats = [](const fw::LogHistogram& h) {
    return nlohmann::json{{"p50", static_cast<double>(h.percentile(0.5)) * 1e-3},
                          {"p99", static_cast<double>(h.percentile(0.99)) * 1e-3},
                          {"p999", static_cast<double>(h.percentile(0.999)) * 1e-3},
                          {"max", static_cast<double>(h.max()) * 1e-3},
                          {"n", h.count()}};
  };
  const fw::LogHistogram& calls = loop.syscalls_per_cycle;
  const double calls_mean = calls.mean();
  {
    nlohmann::json j;
    j["interface"] = ifname;
    j["mode"] = mode;
    j["deadlines"] = deadlines;
    j["cycles"] = loop.cycles;
    j["run_cycles"] = loop.run_cycles;
    j["overruns"] = loop.overruns;
    j["skipped_slots"] = loop.skipped_slots;
    j["incomplete_cycles"] = loop.incomplete_cycles;
    j["safe_cycles"] = loop.safe_cycles;
    j["rx_overflow_frames"] = sock.counters().rx_overflow;
    // Kernel filters: what the counting socket saw; user-space filters: the port's count.
    std::optional<std::uint64_t> filtered;
    if (!sock.kernel_filtering())
      filtered = sock.counters().rx_filtered;
    else if (drop_counter)
      filtered = drop_counter->count();
    j["rx_filtered_frames"] = filtered ? nlohmann::json(*filtered) : nlohmann::json(nullptr);
    j["link_down_events"] = sock.counters().link_down_events;
    j["sync_to_command_us"] = us_stats(latency);
    j["compute_us"] = us_stats(loop.compute_ns);
    j["syscalls_per_cycle"] = {{"mean", calls_mean},
                               {"p50", calls.percentile(0.5)},
                               {"p99", calls.percentile(0.99)},
                               {"max", calls.max()},
                               {"cycles", calls.count()},
                               {"counted",
                                "cycles outside the safe phase, wake-up to commands sent: clock_nanosleep, ppoll, "
                                "recvmmsg, sendmmsg, ioctl, write (candump.log) and clock reads"}};
    j["fault"] = loop.faulted ? nlohmann::json(ctl::fault_text(loop.fault, ifname)) : nlohmann::json(nullptr);
    j["fault_node"] = loop.fault.node;
    if (loop.faulted) {
      nlohmann::json drives = nlohmann::json::array();
      for (std::size_t i = 0; i < 3; ++i) {
        const auto& d = loop.safe[i];
        drives.push_back({{"node", i + 1},
                          {"confirmed", d.confirmed},
                          {"last_state", hal::cia402::name(d.last_state)},
                          {"reported_after_fault", d.reported_after_fault}});
      }
      j["safe_state"] = {{"confirmed", loop.safe_confirmed()}, {"drives", drives}};
      j["safe_state_confirmed"] = loop.safe_confirmed();
    } else {
      j["safe_state"] = nullptr;
      j["safe_state_confirmed"] = nullptr;
    }
    j["rx_rejected_frames"] = loop.rx_rejected;
    j["rx_unknown_frames"] = loop.rx_unknown;
    j["rt_warning"] = rt_warn;
    if (const std::string e = sim::write_file(out_dir + "/ctl.json", j.dump(2) + "\n"); !e.empty()) {
      std::fprintf(stderr, "flexarm-ctl: error: %s\n", e.c_str());
      rc = 1;
    }
  }
  if (!quiet) sim::print_summary(std::cout, res.summary);
  std::printf("flexarm-ctl: %" PRIu64 " cycles (%" PRIu64 " running), %" PRIu64 " overruns, %" PRIu64
              " incomplete; SYNC-to-command latency p50 %.1f us, p99 %.1f us, max %.1f us (CLOCK_MONOTONIC); "
              "%.2f system calls per cycle\n",
              loop.cycles, loop.run_cycles, loop.overruns, loop.incomplete_cycles, static_cast<double>(p50) * 1e-3,
              static_cast<double>(p99) * 1e-3, static_cast<double>(pmax) * 1e-3, calls_mean);
  const std::string safe_text = loop.faulted ? ctl::safe_state_text(loop.safe) : std::string();
  if (g_signal != 0) {
    std::fprintf(stderr, "flexarm-ctl: stopped by signal %d: safe state (zero torque, quick stop) %s\n",
                 static_cast<int>(g_signal), safe_text.c_str());
    return 128 + g_signal;
  }
  if (loop.faulted) {
    std::fprintf(stderr, "flexarm-ctl: FAULT: %s; safe state: zero torque, quick stop on all drives; logs in %s\n",
                 ctl::fault_text(loop.fault, ifname).c_str(), out_dir.c_str());
    std::fprintf(stderr, "flexarm-ctl: safe state %s\n", safe_text.c_str());
    return loop.safe_confirmed() ? 3 : 4;
  }
  return rc;
}

}  // namespace

// An exception that escaped (out of memory, a library's error) is a run-time error with
// its message, exit 1, not std::terminate.
int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-ctl: error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "flexarm-ctl: error: unknown exception\n");
  }
  return 1;
}
