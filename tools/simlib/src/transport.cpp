#include "flexarm/sim/transport.hpp"

#include <cmath>
#include <string>

#include "flexarm/sim/config.hpp"

namespace flexarm::sim {

TransportKind parse_transport(std::string_view name) {
  if (name == "ideal") return TransportKind::kIdeal;
  if (name == "delayed-quantised") return TransportKind::kDelayedQuantised;
  if (name == "canopen") return TransportKind::kCanopen;
  if (name == "can") {
    throw ConfigError(
        "transport 'can' was renamed 'delayed-quantised' (one period of actuation delay and the torque rounded to the "
        "torque step; the law sees the true state); the CAN protocol itself is 'canopen'");
  }
  throw ConfigError("unknown transport '" + std::string(name) + "' (ideal, delayed-quantised or canopen)");
}

std::string_view transport_name(TransportKind k) {
  switch (k) {
    case TransportKind::kIdeal: return "ideal";
    case TransportKind::kDelayedQuantised: return "delayed-quantised";
    case TransportKind::kCanopen: return "canopen";
  }
  return "ideal";
}

double quantise_torque(double tau_Nm, double step_Nm) {
  if (!(step_Nm > 0.0)) return tau_Nm;
  return std::round(tau_Nm / step_Nm) * step_Nm;
}

Joint3 Transport::apply(const Joint3& commanded_Nm) {
  if (cfg_.kind != TransportKind::kDelayedQuantised) return commanded_Nm;
  const Joint3 applied = pending_;  // one control period of actuation delay
  for (std::size_t i = 0; i < 3; ++i) pending_[i] = quantise_torque(commanded_Nm[i], cfg_.torque_step_Nm);
  return applied;
}

}  // namespace flexarm::sim
