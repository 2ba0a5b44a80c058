// The host side of flexarm-ctl's controller loop: the loop itself is the firmware's
// (fw::LockstepRunner, firmware/include/flexarm/fw/lockstep_runner.hpp: start-up, the 1 kHz
// cycle fw::Cycle<S>, S = double, float or fw::FixedPoint by SimConfig::scalar, stop / safe
// state); this library adapts it to a run of the simulator's configuration
// (sim::SimConfig -> fw::CycleConfig, fw::LockstepRunConfig) and records it with the
// flexarm-sim recorder (sim::RunRecorder), against any hal::CanPort. What the loop needs
// from the platform is the small Platform interface (an fw::LoopPlatform): how to wait for
// frames, the wall clock, sleeping until a wall time, whether a stop was requested.
// Implementations:
//   - flexarm-ctl (can_bridge/ctl/main.cpp): SocketCAN, ppoll, clock_nanosleep, signals;
//   - flexarm-sim --transport canopen (tools/simlib_canopen/src/canopen_run.cpp): in-process,
//     "waiting" runs the emulated plant (EmulatedBus) and the wall clock is virtual.
// Both run this same code, so a lock-step HIL run and the in-process run execute the same
// controller code path. docs/hil.md "Controller side", "HIL vs simulation".
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "flexarm/fw/controller_loop.hpp"
#include "flexarm/fw/cycle.hpp"
#include "flexarm/fw/startup.hpp"
#include "flexarm/hal/can.hpp"
#include "flexarm/hal/joint_drive.hpp"
#include "flexarm/sim/config.hpp"
#include "flexarm/sim/run.hpp"

namespace flexarm::ctl {

class Platform {
 public:
  Platform() = default;
  Platform(const Platform&) = delete;
  Platform& operator=(const Platform&) = delete;
  Platform(Platform&&) = delete;
  Platform& operator=(Platform&&) = delete;
  virtual ~Platform() = default;
  /// Monotonic wall clock, ns (flexarm-ctl: CLOCK_MONOTONIC; in-process: virtual).
  [[nodiscard]] virtual std::uint64_t wall_ns() const = 0;
  /// Blocks until the port has frames to receive or timeout_ns of wall time passed;
  /// true when frames are (probably) readable.
  virtual bool wait_readable(std::uint64_t timeout_ns) = 0;
  /// Sleeps until the wall clock reaches abs_ns (returns early on a stop request).
  virtual void sleep_until(std::uint64_t abs_ns) = 0;
  /// A stop was requested (SIGINT / SIGTERM): the loop goes to the safe state.
  [[nodiscard]] virtual bool stop_requested() const = 0;
  /// System calls made so far by the platform and its port, clock reads included
  /// (flexarm-ctl counts them; 0 where not counted). Sampled per cycle.
  [[nodiscard]] virtual std::uint64_t kernel_calls() const { return 0; }
};

/// The deadlines of a run (flexarm-ctl --deadlines; docs/hil.md "Deadline profiles").
/// "cia" is docs/can-protocol.md's and the only one for real drives; "slow-host" exists
/// only so that the real-time HIL runs end to end on a host that cannot keep 1 kHz (the
/// qemu TCG guest: cycles of 2-20 ms), and must be named wherever its results are shown.
/// The plant side of slow-host is flexarm-plant --sync-window off.
struct DeadlineProfile {
  const char* name = "cia";
  std::uint16_t heartbeat_consumer_ms = hal::canopen::kHeartbeatConsumer_ms;  ///< 0x1016 on the drives and the master's
  std::uint16_t rpdo_deadline_ms = hal::canopen::kRpdoDeadline_ms;            ///< 0x1400:05 on the drives
  std::uint64_t feedback_deadline_ns = hal::canopen::kFeedbackDeadline_ns;    ///< master: TPDO1 age
};
inline constexpr DeadlineProfile kCiaDeadlines{};
inline constexpr DeadlineProfile kSlowHostDeadlines{"slow-host", 2000, 100, 100'000'000};

struct LoopConfig {
  /// lock-step: cycle k at simulated time t0 + k period (received frames restamped with
  /// it); each cycle waits for all four TPDO1 up to plant_timeout_ns of wall time in all
  /// (a bound only a dead plant reaches; fw::CycleConfig::lockstep says what an incomplete
  /// cycle means); else real time on the platform's wall clock with the 700 us collect
  /// deadline.
  bool lockstep = true;
  std::uint64_t plant_timeout_ns = 5'000'000'000ULL;  ///< flexarm-ctl --timeout-ms
  DeadlineProfile deadlines = kCiaDeadlines;          ///< flexarm-ctl --deadlines
  std::string plant_name;                             ///< summary.json "plant"
  std::string transport_name = "can";                 ///< summary.json "transport"
  std::string ifname;                                 ///< named in bus / interface fault messages
};

/// The start-up parameters and cycle configuration the loop uses for cfg and the mode
/// (the CiA deadlines of docs/can-protocol.md in both modes; lock-step: every SYNC must
/// be answered in its cycle).
fw::StartupParams startup_params(const sim::SimConfig& cfg);
/// cfg's double parameters converted to the controller scalar S (fw::convert_params);
/// instantiated for double and float.
template <class S> fw::CycleConfig<S> cycle_config(const sim::SimConfig& cfg, bool lockstep);

/// What one drive last told the master about its CiA 402 state, after the safe phase.
struct DriveSafeState {
  /// The last statusword says the drive does not follow a target (quick stop active,
  /// switch on disabled, fault, ...); false for operation enabled or no statusword at all
  /// (e.g. a drive put in NMT stopped, which sends no PDO, or a dead plant).
  bool confirmed = false;
  hal::cia402::State last_state = hal::cia402::State::kUnknown;
  bool reported_after_fault = false;  ///< that statusword came at or after the fault
};
/// Pure: the confirmation for each drive from the master's view and the fault time.
std::array<DriveSafeState, 3> safe_state_of(const std::array<hal::JointDriveState, 3>& drives,
                                            std::uint64_t fault_t_ns);

struct LoopResult {
  bool started = false;              ///< start-up completed (otherwise nothing ran)
  bool interrupted = false;          ///< stop requested during start-up
  fw::StartupError startup_error{};  ///< !started && !interrupted
  sim::RunResult run;                ///< samples + summary (base state = the estimate)
  /// fw::CycleTiming of every cycle, as fixed-size histograms: latency_ns of every cycle;
  /// kernel_calls and compute_ns of the cycles outside the safe phase (compute: real time,
  /// the cycles with feedback).
  fw::LogHistogram latency_ns;
  fw::LogHistogram syscalls_per_cycle;
  fw::LogHistogram compute_ns;
  std::uint64_t cycles = 0, run_cycles = 0, overruns = 0, skipped_slots = 0, incomplete_cycles = 0;
  std::uint64_t safe_cycles = 0;  ///< cycles in the safe phase (fault cycle included)
  bool faulted = false;
  fw::CycleFault fault{};
  /// faulted: per drive, whether it confirmed the safe state (flexarm-ctl exit 4 if not all).
  std::array<DriveSafeState, 3> safe{};
  [[nodiscard]] bool safe_confirmed() const { return safe[0].confirmed && safe[1].confirmed && safe[2].confirmed; }
  bool plant_timeout = false;
  /// Frames the master received and rejected (wrong length/id, RTR, out of range,
  /// late), summed over the drives and the gauge, and frames with an unknown COB-ID.
  std::uint64_t rx_rejected = 0;
  std::uint64_t rx_unknown = 0;
};

/// Told of every cycle whose control law ran, with the recorded sample (in-process runs
/// use it to pair the plant's truth with the sample).
class SampleObserver {
 public:
  SampleObserver() = default;
  SampleObserver(const SampleObserver&) = delete;
  SampleObserver& operator=(const SampleObserver&) = delete;
  SampleObserver(SampleObserver&&) = delete;
  SampleObserver& operator=(SampleObserver&&) = delete;
  virtual ~SampleObserver() = default;
  virtual void sample(const sim::Sample& x) = 0;
};

/// Start-up, cycles until the motion + hold is over (then stop and disable) or a fault
/// (then the safe state until the drives confirm), NMT enter pre-operational. The port
/// is used as given (in lock-step, received frames are restamped with the simulated time).
/// The controller runs in cfg.scalar (fw::Cycle<double> or fw::Cycle<float>).
LoopResult run_controller(hal::CanPort& port, Platform& platform, const sim::SimConfig& cfg, const LoopConfig& lc,
                          SampleObserver* observer = nullptr);

/// "node N: cause (detail)" for a cycle fault, as flexarm-ctl prints it.
std::string fault_text(const fw::CycleFault& f, const std::string& ifname = {});
/// "node N: step: error (abort code / values)" for a start-up failure.
std::string startup_text(const fw::StartupError& e);
/// "confirmed by drives 1, 2; NOT confirmed by drive 3 (last statusword: operation enabled)".
std::string safe_state_text(const std::array<DriveSafeState, 3>& safe);

}  // namespace flexarm::ctl
