// flexarm-plant: the emulated arm on a CAN interface (docs/hil.md "Plant side").
//   flexarm-plant --if vcan0 --mode lockstep --truth truth.csv
// Exit status: 0 after SIGTERM/SIGINT or --max-time, 1 on a run-time error (interface,
// model, truth file), 2 on bad flags.
#include <CLI/CLI.hpp>
#include <sched.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cctype>
#include <cinttypes>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <exception>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "flexarm/can_bridge/filter_drop_counter.hpp"
#include "flexarm/can_bridge/monotonic_clock.hpp"
#include "flexarm/can_bridge/socketcan_port.hpp"
#include "flexarm/hal/cia402.hpp"
#include "flexarm/plant/nodes/emulated_bus.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int /*signal*/) { g_stop = 1; }

/// --gauge-stall-after: passes everything through except the gauge's TPDO1 (0x184) once
/// the plant's simulated time has passed the given value (a stale gauge for fault tests;
/// heartbeats and SDO keep going). Dropped frames are counted.
class GaugeStallPort final : public flexarm::hal::CanPort {
 public:
  GaugeStallPort(flexarm::hal::CanPort& inner, double stall_after_s) : inner_(inner), stall_after_s_(stall_after_s) {}
  void set_bus(flexarm::plant::nodes::EmulatedBus* bus) { bus_ = bus; }
  std::size_t send(std::span<const flexarm::hal::CanFrame> frames) override {
    if (stall_after_s_ < 0.0 || bus_ == nullptr || bus_->plant().time_s() <= stall_after_s_) {
      return inner_.send(frames);
    }
    std::size_t done = 0;
    std::size_t begin = 0;
    for (std::size_t i = 0; i <= frames.size(); ++i) {
      if (i < frames.size() && frames[i].id != kGaugeTpdo1) continue;
      if (i > begin) done += inner_.send(frames.subspan(begin, i - begin));
      if (i < frames.size()) {
        ++stalled_;
        ++done;  // consumed on purpose, not a port drop
      }
      begin = i + 1;
    }
    return done;
  }
  std::size_t receive(std::span<flexarm::hal::RxFrame> out) override { return inner_.receive(out); }
  [[nodiscard]] flexarm::hal::CanBusState bus_state() override { return inner_.bus_state(); }
  [[nodiscard]] flexarm::hal::CanPortCounters counters() const override { return inner_.counters(); }
  [[nodiscard]] std::uint64_t stalled() const { return stalled_; }

 private:
  static constexpr std::uint32_t kGaugeTpdo1 = 0x184;
  flexarm::hal::CanPort& inner_;
  double stall_after_s_;
  flexarm::plant::nodes::EmulatedBus* bus_ = nullptr;
  std::uint64_t stalled_ = 0;
};

/// A number option that must be finite and in [lo, hi]: CLI11's Range and
/// NonNegativeNumber let NaN through (every comparison with it is false), and a NaN or
/// huge value cast to an integer (--reaction-ms, --max-time) is undefined behaviour.
CLI::Validator finite_in(double lo, double hi) {
  char range[96];
  std::snprintf(range, sizeof range, "[%.10g, %.10g]", lo, hi);
  const std::string text = range;
  return {[lo, hi, text](std::string& in) -> std::string {
            char* end = nullptr;
            const double v = std::strtod(in.c_str(), &end);
            if (in.empty() || end == in.c_str() || *end != '\0' || !std::isfinite(v) || v < lo || hi < v) {
              return "needs a finite number in " + text + ", got '" + in + "'";
            }
            return {};
          },
          "NUMBER in " + text};
}

/// Linux interface names (dev_valid_name): 1-15 bytes, no '/', ':' or white space, not
/// "." or "..". Returns the problem, empty if the name is valid.
std::string interface_name_problem(const std::string& n) {
  if (n.empty()) return "is empty";
  if (n.size() > 15) return "is longer than 15 characters (IFNAMSIZ)";
  if (n == "." || n == "..") return "is not an interface name";
  for (const char c : n) {
    if (c == '/' || c == ':' || std::isspace(static_cast<unsigned char>(c)) != 0) {
      return "contains '/', ':' or white space";
    }
  }
  return {};
}

/// The loop's wait for frames (real time: SYNCs come every period; idle: a jiffy).
constexpr std::uint64_t kWaitNs = 1'000'000;

/// Real time: SCHED_FIFO 70, below flexarm-ctl's 80, so that on one CPU its wake-up for
/// the next SYNC preempts the physics (which catches up with the wall clock in up to 50
/// steps per call). Lock-step stays SCHED_OTHER: two SCHED_FIFO processes in ping-pong
/// would take the one CPU of a guest from everything else (a fault test's injection
/// waited for the end of the run). No mlockall: MuJoCo's mappings are large and the qemu
/// guest has 512 MB. Returns a warning or "".
std::string realtime_setup() {
  sched_param sp{};
  sp.sched_priority = 70;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
    return std::string("SCHED_FIFO priority 70 refused (") + std::strerror(errno) + ")";
  }
  return {};
}

const char* nmt_name(flexarm::hal::canopen::NmtState s) {
  using S = flexarm::hal::canopen::NmtState;
  switch (s) {
    case S::kBootUp: return "init";
    case S::kStopped: return "stopped";
    case S::kOperational: return "operational";
    case S::kPreOperational: return "pre-operational";
  }
  return "?";
}

int run_main(int argc, char** argv) {
  using namespace flexarm;
  using plant::nodes::BusConfig;
  using plant::nodes::StepMode;

  CLI::App app{
      "flexarm-plant: three emulated CiA 402 drives and the strain gauge of the "
      "flexarm around a MuJoCo plant, on a SocketCAN interface"};
  const char* env_if = std::getenv("FLEXARM_CAN_IF");
  std::vector<std::string> ifnames;  // a vector: two names get a message about the interface
  std::string mode = "lockstep";
  std::string q0_text = "0,20,20";
  std::string truth;
  std::string sync_window = "auto";
  double max_time_s = 0.0;
  double reaction_ms = 10.0;
  double gauge_stall_s = -1.0;
  // More than flexarm-ctl's --timeout-ms (5000): a stall of both processes longer than that
  // is then reported by the controller ("plant not answering"), not by the drives.
  double master_silence_ms = 6000.0;
  bool quiet = false;
  BusConfig cfg;
  auto& s = cfg.sensors;
  app.add_option("--if", ifnames, "CAN interface, one (default $FLEXARM_CAN_IF)");
  app.add_option("--mode", mode,
                 "lockstep: one control period per SYNC; realtime: physics "
                 "follows the wall clock")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--q0-deg", q0_text, "Initial joint angles q1,q2,q3 [deg]")->capture_default_str();
  // The gauge's range (INT32 nm, hal/units.hpp): a start outside it cannot be reported.
  app.add_option("--base-x0", cfg.base_x0_m, "Initial base deflection [m]")
      ->check(finite_in(-2.147483647, 2.147483647))
      ->capture_default_str();
  app.add_option("--truth", truth, "Write the true state per period to this CSV file");
  // 1e7 s (116 days) keeps max_time_s * 1e9 well inside the uint64 nanosecond count.
  app.add_option("--max-time", max_time_s,
                 "Stop after this many wall-clock seconds (0: "
                 "until SIGTERM/SIGINT)")
      ->check(finite_in(0.0, 1e7))
      ->capture_default_str();
  app.add_option("--encoder-cpr", s.encoder_counts_per_rev,
                 "Emulated encoder resolution [counts/rev] (protocol: 1048576 = 2^20)")
      ->check(CLI::Range(1U, 16777216U))
      ->capture_default_str();
  app.add_option("--gauge-resolution", s.gauge_resolution_m, "Gauge quantisation step [m]")
      ->check(finite_in(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--pos-noise", s.position_noise_rad, "Encoder noise sigma [rad]")
      ->check(finite_in(0.0, 1e3))
      ->capture_default_str();
  app.add_option("--vel-noise", s.velocity_noise_rad_s, "Velocity noise sigma [rad/s]")
      ->check(finite_in(0.0, 1e3))
      ->capture_default_str();
  app.add_option("--torque-noise", s.torque_noise_Nm, "Torque actual noise sigma [Nm]")
      ->check(finite_in(0.0, 1e3))
      ->capture_default_str();
  app.add_option("--deflection-noise", s.deflection_noise_m, "Gauge noise sigma [m]")
      ->check(finite_in(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--delay-periods", s.delay_periods, "Extra measurement delay [periods]")
      ->check(CLI::Range(0U, plant::nodes::SensorConfig::kMaxDelayPeriods))
      ->capture_default_str();
  app.add_option("--seed", s.seed, "Noise RNG seed")->capture_default_str();
  app.add_option("--sync-window", sync_window,
                 "Discard RPDOs later than 0x1007 after SYNC: "
                 "on|off|auto (auto: off in lockstep)")
      ->check(CLI::IsMember({"on", "off", "auto"}))
      ->capture_default_str();
  app.add_option("--reaction-ms", reaction_ms, "Quick stop / fault reaction time [ms]")
      ->check(finite_in(0.0, 10000.0))
      ->capture_default_str();
  app.add_option("--gauge-stall-after", gauge_stall_s,
                 "Fault test: stop sending the gauge TPDO1 (0x184) once the plant's simulated "
                 "time exceeds SECONDS (heartbeats go on); default: never")
      ->check(finite_in(0.0, 1e7));
  app.add_option("--master-silence-ms", master_silence_ms,
                 "Lock-step: wall time without a frame from the master after which the nodes' "
                 "time follows the wall clock, so that their CiA deadlines (RPDO 3 ms, heartbeat "
                 "250 ms) detect a dead master (docs/hil.md \"Lock-step rule\")")
      ->check(finite_in(1.0, 600000.0))
      ->capture_default_str();
  app.add_option("--model", cfg.model_path, "MJCF model")->capture_default_str();
  app.add_flag("-q,--quiet", quiet, "No start-up line");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  {
    std::vector<double> q;
    std::stringstream ss(q0_text);
    std::string item;
    bool ok = true;
    while (std::getline(ss, item, ',')) {
      char* end = nullptr;
      const double v = std::strtod(item.c_str(), &end);
      // The range of flexarm-sim's scenario.q0_deg.
      if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(v) || v < -360.0 || v > 360.0) {
        ok = false;
      }
      q.push_back(v);
    }
    if (!ok || q.size() != 3) {
      std::fprintf(stderr,
                   "flexarm-plant: --q0-deg needs three finite numbers q1,q2,q3 in degrees, "
                   "each in [-360, 360], got '%s'\n",
                   q0_text.c_str());
      return 2;
    }
    for (std::size_t i = 0; i < 3; ++i) cfg.q0_rad[i] = q[i] * hal::units::kPi / 180.0;
  }
  if (ifnames.size() > 1) {
    std::string all;
    for (const auto& n : ifnames) all += (all.empty() ? "'" : ", '") + n + "'";
    std::fprintf(stderr, "flexarm-plant: --if takes one CAN interface, got %zu: %s\n", ifnames.size(), all.c_str());
    return 2;
  }
  const std::string ifname = !ifnames.empty() ? ifnames[0] : env_if != nullptr ? env_if : "";
  if (ifname.empty()) {
    std::fprintf(stderr,
                 "flexarm-plant: no CAN interface: pass --if NAME or set "
                 "FLEXARM_CAN_IF\n");
    return 2;
  }
  if (const std::string p = interface_name_problem(ifname); !p.empty()) {
    std::fprintf(stderr, "flexarm-plant: CAN interface name '%s' %s\n", ifname.c_str(), p.c_str());
    return 2;
  }
  cfg.mode = mode == "realtime" ? StepMode::kRealTime : StepMode::kLockStep;
  cfg.node.enforce_sync_window = sync_window == "on" || (sync_window == "auto" && cfg.mode == StepMode::kRealTime);
  cfg.node.reaction_time_ns = static_cast<std::uint64_t>(reaction_ms * 1e6);
  cfg.truth_csv = truth;
  cfg.master_silence_ns = static_cast<std::uint64_t>(master_silence_ms * 1e6);

  // Kernel filters: only what a master sends to nodes 1-4 (NMT, SYNC, RPDO1/2, SDO,
  // its heartbeat). A flood of other ids never fills the receive queue.
  can_bridge::SocketCanOptions so;
  for (std::uint32_t id : {0x000U, 0x080U, 0x77FU}) so.filters.push_back({id, 0x7FF});
  for (std::uint32_t n = 1; n <= 4; ++n) {
    for (std::uint32_t fc : {0x200U, 0x300U, 0x600U}) {
      if (n <= 3 || fc == 0x600U) so.filters.push_back({fc + n, 0x7FF});
    }
  }
  auto opened = can_bridge::SocketCanPort::open(ifname.c_str(), so);
  if (!opened) {
    std::fprintf(stderr, "flexarm-plant: %s\n", opened.error.c_str());
    return 1;
  }
  auto& port = *opened.port;
  // What the kernel filters drop is counted (printed at the end): every id but the
  // accepted ones and the nodes' own (EMCY, TPDO1/2, SDO responses, heartbeats).
  std::vector<can_bridge::CanIdFilter> not_counted = so.filters;
  for (std::uint32_t n = 1; n <= 4; ++n) {
    for (std::uint32_t fc : {0x080U, 0x180U, 0x280U, 0x580U, 0x700U}) not_counted.push_back({fc + n, 0x7FF});
  }
  auto drop_counter =
      can_bridge::FilterDropCounter::open_for(port.kernel_filtering(), ifname, not_counted, "flexarm-plant");
  GaugeStallPort bus_port(port, gauge_stall_s);
  auto created = plant::nodes::EmulatedBus::create(bus_port, cfg);
  if (!created) {
    std::fprintf(stderr, "flexarm-plant: %s\n", created.error.c_str());
    return 1;
  }
  auto& bus = *created.bus;
  bus_port.set_bus(&bus);

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);

  const std::uint64_t t0 = can_bridge::monotonic_ns();
  const auto max_ns = static_cast<std::uint64_t>(max_time_s * 1e9);
  // The nodes power up now: frames queued while the model was loading were sent before
  // they existed (a real node never sees those; e.g. a master's NMT reset communication
  // would reboot them again in the middle of its configuration).
  {
    std::array<hal::RxFrame, 64> before{};
    while (port.receive(before) > 0) {
    }
  }
  bus.poll(t0);  // boot-up messages
  // The start-up line is the readiness signal (tools/hil-launch.sh): written after the
  // boot-ups, so every frame a controller sends from now on reaches the nodes.
  if (!quiet) {
    std::fprintf(stderr, "flexarm-plant: %s, %s, q0 %s deg, nodes 1-4%s%s\n", ifname.c_str(), mode.c_str(),
                 q0_text.c_str(), truth.empty() ? "" : ", truth ", truth.c_str());
  }
  const std::string rt_warn = cfg.mode == StepMode::kRealTime ? realtime_setup() : std::string();
  if (!rt_warn.empty() && !quiet) std::fprintf(stderr, "flexarm-plant: warning: %s\n", rt_warn.c_str());
  // One system call per wake-up waits for frames and takes them in (recvmmsg with
  // MSG_WAITFORONE and SO_RCVTIMEO 1 ms, which the kernel rounds up to one jiffy: 4 ms at
  // HZ=250 when the bus is idle; SYNCs wake it every period). The time is the newest
  // kernel receive stamp of the batch; the clock is read only when the wait timed out.
  // Per SYNC: the SYNC's batch, the TPDO1 batch (one sendmmsg), the commands' batch.
  const std::uint64_t calls0 = port.kernel_calls();
  const std::uint64_t syncs0 = bus.stats().syncs;
  std::uint64_t clock_reads = 0;
  std::uint64_t now = t0;
  while (g_stop == 0) {
    if (port.fetch(kWaitNs) > 0) {
      now = std::max(now, port.newest_rx_ns());
    } else {
      now = std::max(now, can_bridge::monotonic_ns());
      ++clock_reads;
    }
    bus.service(now);
    if (max_ns != 0 && now - t0 >= max_ns) break;
  }
  const std::uint64_t loop_calls = port.kernel_calls() - calls0 + clock_reads;
  const std::uint64_t loop_syncs = bus.stats().syncs - syncs0;
  const std::string truth_error = bus.close_truth();
  const auto st = bus.stats();
  const auto& x = bus.last_sample();
  std::string drives;
  for (std::size_t i = 0; i < 3; ++i) {
    auto& d = bus.drive(i);
    drives += (i != 0u ? "; " : "") + std::to_string(i + 1) + " " + nmt_name(d.core().nmt()) + "/" +
              hal::cia402::name(d.cia402_state());
  }
  if (gauge_stall_s >= 0.0) {
    std::printf("flexarm-plant: gauge TPDO1 stalled after plant t=%.3f s: %" PRIu64 " frames not sent\n", gauge_stall_s,
                bus_port.stalled());
  }
  std::string filtered = "unknown";
  if (!port.kernel_filtering())
    filtered = std::to_string(port.counters().rx_filtered);
  else if (auto n = drop_counter ? drop_counter->count() : std::nullopt)
    filtered = std::to_string(*n);
  std::printf("flexarm-plant: %.3f s wall, rx %" PRIu64 " tx %" PRIu64 " (dropped %" PRIu64
              ") frames, %s filtered, %" PRIu64 " SYNCs, %" PRIu64 " steps, %" PRIu64
              " EMCYs, plant t=%.3f s q=(%.4f,%.4f,%.4f) rad x_b=%.3e m, drives %s; gauge %s\n",
              static_cast<double>(can_bridge::monotonic_ns() - t0) * 1e-9, st.rx_frames, st.tx_frames, st.tx_dropped,
              filtered.c_str(), st.syncs, st.steps, st.emcy_sent, bus.plant().time_s(), x.state.q_rad[0],
              x.state.q_rad[1], x.state.q_rad[2], x.state.base_x_m, drives.c_str(), nmt_name(bus.gauge().core().nmt()));
  std::printf("flexarm-plant: %" PRIu64 " system calls in the loop (clock reads included), %.2f per SYNC\n", loop_calls,
              loop_syncs == 0 ? 0.0 : static_cast<double>(loop_calls) / static_cast<double>(loop_syncs));
  if (!truth_error.empty()) {
    std::fprintf(stderr, "flexarm-plant: error: %s\n", truth_error.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

// An exception that escaped (out of memory, a library's error) is a run-time error with
// its message, exit 1, not std::terminate.
int main(int argc, char** argv) {
  try {
    return run_main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-plant: error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "flexarm-plant: error: unknown exception\n");
  }
  return 1;
}
