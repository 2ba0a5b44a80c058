// flexarm-sim --transport canopen: the firmware's CANopen controller loop (flexarm_ctl_loop:
// fw::Startup, fw::Cycle<S> in cfg.scalar, the base-state estimator, the control law, the recorder),
// i.e. exactly what flexarm-ctl runs, against plant_sim's emulated drives and strain gauge
// (plant::nodes::EmulatedBus, lock-step, noise-free sensors at the protocol's resolution)
// over two in-memory CAN ports, in one process. Library flexarm_sim_canopen.
//
// The in-process platform: "waiting for frames" moves the controller's frames to the
// plant's port, runs EmulatedBus::service(now), and moves the plant's answers back; the
// wall clock is virtual (it advances response_ns per answered wait and the whole timeout
// when nothing comes), so the run is deterministic: the same SimConfig gives bit-identical
// results. Uses the bus configuration flexarm-plant uses in lock-step (SYNC window off,
// 10 ms reaction time, default sensors) and the start-up parameters / deadlines
// flexarm-ctl uses in lock-step. docs/simulator.md "Transport model", docs/hil.md
// "HIL vs simulation".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "flexarm/sim/config.hpp"
#include "flexarm/sim/run.hpp"

namespace flexarm::sim {

struct CanopenOptions {
  /// Write the plant's truth CSV here (flexarm-plant --truth format; empty: off).
  std::string truth_csv;
  /// Keep CanopenResult::truth (one row per sample, in RAM); flexarm-sim does not.
  bool keep_truth = true;
  /// Virtual wall time one answered wait takes (1 ms: the plant's heartbeat, TPDO2
  /// inhibit and watchdog timers see about the simulated time, as in real time).
  std::uint64_t response_ns = 1'000'000;
};

/// The plant's true state at the SYNC of one recorded sample (what the sensors measured).
struct TruthRow {
  double t_s = 0.0;  ///< control-law time of the sample
  double base_x_m = 0.0;
  double base_v_m_s = 0.0;
  double base_a_m_s2 = 0.0;
  Joint3 q_rad{};
  Joint3 qd_rad_s{};
};

struct CanopenResult {
  RunResult run;                ///< samples (base state = the estimate) + summary; error if not run
  std::vector<TruthRow> truth;  ///< one per sample of run.samples
  std::uint64_t cycles = 0;     ///< controller cycles (enabling, running, stopping / safe)
  std::uint64_t run_cycles = 0;
  std::uint64_t incomplete_cycles = 0;
  std::uint64_t overruns = 0;
  std::uint64_t syncs = 0;           ///< SYNCs the plant received (= physics periods)
  std::uint64_t run_start_sync = 0;  ///< index of the SYNC of the first running cycle (truth CSV row k)
  double virtual_wall_s = 0.0;
};

/// Runs cfg through the CANopen loop (cfg.transport.kind is not consulted; the plant is
/// always the MuJoCo model behind the emulated nodes).
CanopenResult run_canopen(const SimConfig& cfg, const CanopenOptions& opt = {});

}  // namespace flexarm::sim
