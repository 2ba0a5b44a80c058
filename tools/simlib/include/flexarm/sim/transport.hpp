// Transport model between controller and drives. "ideal": the commanded torque reaches
// the plant in the same control period. "delayed-quantised" (named "can" before; that
// name is refused with a message naming this one): one control period of actuation delay
// (the command computed at cycle k acts during cycle k+1) and the torque quantised to
// the bus resolution (default: one LSB of the CiA 402 torque PDO, hal::units), as a CAN
// drive interface would; the sensors are not modelled (the law sees the true state). "canopen": not a model but the real thing in one process: the
// firmware's CANopen controller loop (fw::Cycle, fw::Startup, the estimator) against the
// emulated drives and gauge of plant_sim (EmulatedBus, lock-step) over in-memory CAN
// ports; run by run_canopen() (canopen_run.hpp, library flexarm_sim_canopen), not by
// run_scenario() / Transport.
#pragma once

#include <array>
#include <string_view>

#include "flexarm/hal/units.hpp"

namespace flexarm::sim {

using Joint3 = std::array<double, 3>;

enum class TransportKind { kIdeal, kDelayedQuantised, kCanopen };

struct TransportConfig {
  TransportKind kind = TransportKind::kIdeal;
  /// quantisation step of "delayed-quantised"; 0 disables quantisation
  double torque_step_Nm = hal::units::kTorqueNmPerLsb;
};

TransportKind parse_transport(
    std::string_view name);  // "ideal" | "delayed-quantised" | "canopen"; throws ConfigError (also for the old "can")
std::string_view transport_name(TransportKind k);

/// Round to the nearest multiple of step (ties away from zero); step <= 0: unchanged.
double quantise_torque(double tau_Nm, double step_Nm);

/// The transport's memory: the command waiting for the next period ("delayed-quantised").
class Transport {
 public:
  explicit Transport(const TransportConfig& cfg) : cfg_(cfg) {}
  /// Command computed this period -> torque applied to the plant during this period
  /// ("canopen": unchanged; the emulated drives do the delay and quantisation).
  Joint3 apply(const Joint3& commanded_Nm);
  const TransportConfig& config() const { return cfg_; }

 private:
  TransportConfig cfg_;
  Joint3 pending_{};  ///< "delayed-quantised": last period's (quantised) command; zero before the first
};

}  // namespace flexarm::sim
