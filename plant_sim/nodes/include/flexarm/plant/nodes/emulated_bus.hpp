// The emulated arm on the bus: the four emulated nodes (drives 1-3, gauge 4) around one
// MujocoPlant, behind one hal::CanPort. Linux host code (owns the plant; optional CSV).
//
// Lock-step rule (StepMode::kLockStep): EVERY SYNC advances the physics by exactly one
// control period, in this order:
//   1. sample the plant state (time t_k = k T after k SYNCs);
//   2. each node in NMT operational sends its TPDO1 from the sample (sensor model applied;
//      the torque field is the torque applied over the period that just ended);
//   3. each drive activates the torque latched before this SYNC (RPDO1, clamped to 0x6072,
//      0 unless operation enabled);
//   4. truth row k (state at t_k + the torques now applied);
//   5. MujocoPlant::step(applied torques, T): the plant reaches t_{k+1}.
// RPDOs received after this SYNC are applied at the next one. Wall-clock time plays no part:
// the nodes' timers (heartbeat producer and consumer, RPDO deadline, TPDO2 inhibit and event
// timers, reaction times) run on the lock-step node time, which starts at 0 and advances
// one period per SYNC. Only while the master has been silent (no frame of its COB-IDs) for
// more than master_silence_ns of the caller's now_ns (flexarm-plant: CLOCK_MONOTONIC) does
// node time follow now_ns, so that a dead master is detected by the nodes' CiA deadlines
// (RPDO 3 ms, heartbeat 250 ms) that long after its last frame. A lock-step run therefore
// gives the same frames at the same SYNCs however fast the machine is. At each SYNC the
// nodes' other frames (TPDO2, heartbeats) go out before its TPDO1s, which end the answer.
//
// Real-time rule (StepMode::kRealTime): the physics follows now_ns: from the first SYNC on,
// one period is integrated (with the torques applied at that moment) whenever a period of
// now_ns has elapsed (at most kMaxCatchUpSteps per call; the rest are skipped and counted).
// A SYNC then only does 1-4 on the latest state.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <span>
#include <string>

#include "flexarm/hal/can.hpp"
#include "flexarm/plant/mujoco_plant.hpp"
#include "flexarm/plant/nodes/emulated_nodes.hpp"
#include "flexarm/plant/nodes/sensor_model.hpp"
#include "flexarm/plant/nodes/tx_batch.hpp"

namespace flexarm::sim {
class OutputFile;  // flexarm/sim/output_file.hpp
}

namespace flexarm::plant::nodes {

enum class StepMode : std::uint8_t { kLockStep, kRealTime };

struct BusConfig {
  StepMode mode = StepMode::kLockStep;
  /// Control period T (0x1006 = 1000 us); a multiple of the model timestep.
  std::uint64_t period_ns = hal::canopen::kCyclePeriod_ns;
  /// Initial configuration (Sec. IV.C: 0, 20, 20 deg), base at rest at x0.
  Joint3 q0_rad{0.0, 20.0 * hal::units::kPi / 180.0, 20.0 * hal::units::kPi / 180.0};
  double base_x0_m = 0.0;
  SensorConfig sensors{};
  NodeOptions node{};
  std::string model_path = default_model_path();
  std::string truth_csv;  ///< write the true state per period here (empty: off)
  /// Lock-step: wall time without a frame from the master after which node time follows
  /// the wall clock (a dead master; see the lock-step rule above).
  std::uint64_t master_silence_ns = 6'000'000'000;  // > flexarm-ctl --timeout-ms 5000
  /// Lock-step: the nodes' timers run on node time (the rule above). false: on the
  /// caller's now_ns, as in real time (unit tests of the nodes' own timing).
  bool sync_node_time = true;
};

/// The true state at one SYNC (lock-step) / step (real time), what the truth CSV holds.
struct TruthSample {
  std::uint64_t index = 0;  ///< k: SYNCs (lock-step) / steps (real time) before this one
  double t_s = 0.0;         ///< plant time
  State state{};
  double base_a_m_s2 = 0.0;
  Joint3 tau_Nm{};  ///< applied over [t_k, t_k + T]
};

struct BusStats {
  std::uint64_t rx_frames = 0;
  std::uint64_t tx_frames = 0;   ///< accepted by the port
  std::uint64_t tx_dropped = 0;  ///< refused by the port
  std::uint64_t syncs = 0;
  std::uint64_t steps = 0;          ///< physics periods integrated
  std::uint64_t skipped_steps = 0;  ///< real time: periods not caught up
  std::uint64_t step_failures = 0;  ///< MuJoCo divergence (plant reset to q0, drives fault)
  std::uint64_t emcy_sent = 0;
  std::uint64_t rx_overflow = 0;  ///< frames the port's receive queue lost (EMCY 0x8110)
  std::uint64_t bad_syncs = 0;    ///< SYNC with a wrong DLC / counter: no step (EMCY 0x8240)
};

class EmulatedBus {
 public:
  static constexpr std::size_t kMaxCatchUpSteps = 50;
  static constexpr std::size_t kRxBatch = 64;

  struct CreateResult {
    std::unique_ptr<EmulatedBus> bus;
    std::string error;  ///< model load / truth file / config error
    explicit operator bool() const { return bus != nullptr; }
  };
  /// Loads the plant, resets it to q0, builds the nodes (not yet booted: the first poll()
  /// sends the four boot-up messages).
  [[nodiscard]] static CreateResult create(hal::CanPort& port, const BusConfig& config);

  ~EmulatedBus();
  EmulatedBus(const EmulatedBus&) = delete;
  EmulatedBus& operator=(const EmulatedBus&) = delete;
  EmulatedBus(EmulatedBus&&) = delete;
  EmulatedBus& operator=(EmulatedBus&&) = delete;

  /// Handles received frames in order (SYNC per the rule above); sends the answers in one
  /// batch.
  void on_frames(std::span<const hal::RxFrame> rx, std::uint64_t now_ns);
  /// Timers: boot-up, heartbeats, watchdogs, TPDO2; real time: physics. One send batch.
  void poll(std::uint64_t now_ns);
  /// Convenience: drain the port (batches of kRxBatch) through on_frames, then poll.
  /// Returns the frames received.
  std::size_t service(std::uint64_t now_ns);

  EmulatedDrive& drive(std::size_t i) { return *drives_[i]; }
  EmulatedGauge& gauge() { return gauge_; }
  MujocoPlant& plant() { return *plant_; }
  [[nodiscard]] const BusConfig& config() const { return cfg_; }
  [[nodiscard]] BusStats stats() const;
  /// The nodes' time at the caller's now_ns (lock-step: see the rule above; real time:
  /// now_ns itself).
  [[nodiscard]] std::uint64_t node_now(std::uint64_t now_ns);
  /// Sample taken at the last SYNC (lock-step) / step.
  [[nodiscard]] const TruthSample& last_sample() const { return last_; }
  /// Flushes and closes the truth CSV (also done by the destructor): written as
  /// truth_csv.incomplete and renamed onto truth_csv here (flexarm/sim/output_file.hpp).
  /// Returns the first write error of the whole log ("cannot write '...': No space left
  /// on device"), empty if every row was written; the log is then not renamed.
  std::string close_truth();

 private:
  EmulatedBus(hal::CanPort& port, const BusConfig& config, std::unique_ptr<MujocoPlant> plant);
  void handle_sync(const hal::RxFrame& rx, std::uint64_t now_ns);
  void sample_into(TruthSample& s) const;
  void step_physics();
  void write_truth(const TruthSample& s);
  void flush_tx();
  void note_master_frame(std::uint32_t id, std::uint64_t now_ns);
  void poll_nodes(std::uint64_t node_ns);  ///< the nodes' timers at node time node_ns
  [[nodiscard]] bool lockstep_time() const { return cfg_.mode == StepMode::kLockStep && cfg_.sync_node_time; }

  BusConfig cfg_;
  TxBatch batch_;
  std::unique_ptr<MujocoPlant> plant_;
  EmulatedDrive d1_, d2_, d3_;
  EmulatedGauge gauge_;
  std::array<EmulatedDrive*, 3> drives_{};
  Gaussian rng_;
  std::array<TruthSample, SensorConfig::kMaxDelayPeriods + 1> history_{};
  std::uint64_t history_n_ = 0;
  TruthSample last_{};
  Joint3 stepped_tau_Nm_{};  ///< torques of the last physics step (0 before the first)
  BusStats stats_{};
  bool rt_started_ = false;
  std::uint64_t rt_next_ns_ = 0;
  std::uint64_t node_ns_ = 0;  ///< lock-step node time
  bool master_heard_ = false;
  std::uint64_t master_wall_ns_ = 0;  ///< caller's now_ns of the master's last frame
  std::uint64_t master_node_ns_ = 0;  ///< node time then
  std::uint64_t overflow_seen_ = 0;
  std::uint64_t truth_rows_ = 0;
  std::FILE* truth_ = nullptr;  ///< truth_file_'s stream, nullptr when off or closed
  std::unique_ptr<sim::OutputFile> truth_file_;
  std::string truth_error_;  ///< first write error
};

}  // namespace flexarm::plant::nodes
