// The cycle's fault taxonomy: why the cycle went to the safe state (FaultCause), the
// record of the first fault (CycleFault), and how long the safe phase lasts. Used by the
// cycle (cycle.hpp), its monitors (cycle_monitor.hpp) and every platform that reports a
// fault (flexarm-ctl, the simulator, the board images).
#pragma once

#include <cstdint>

#include "flexarm/fw/control_law.hpp"  // fw::Fault (kControlLaw: which)

namespace flexarm::fw {

/// Why the cycle went to the safe state.
enum class FaultCause : std::uint8_t {
  kNone = 0,
  kHeartbeatLost,       ///< no heartbeat for > 0x1016 consumer time (250 ms)
  kNodeNotOperational,  ///< heartbeat says the node left NMT operational
  kEmcy,                ///< drive sent an EMCY with a nonzero error code
  kDriveFault,          ///< CiA 402 fault / fault reaction active
  kDriveNotEnabled,     ///< drive left operation enabled while running
  kPdoMissing,          ///< drive feedback TPDO1 older than the deadline (3 ms)
  kGaugeStale,          ///< gauge TPDO1 older than the deadline (3 ms)
  kControlLaw,          ///< fw::control_step reported a Fault (torque/speed limit, ...)
  kBusOff,              ///< CanPort::bus_state() bus-off
  kBusErrorPassive,     ///< CanPort::bus_state() error passive
  kInterfaceDown,       ///< CanPort::bus_state() interface down
  kEnableTimeout,       ///< drive did not reach operation enabled in time
  kSendFailed,          ///< the port refused cycle frames (SYNC / commands)
  kPlantNotAnswering,   ///< lock-step: a cycle ended (platform's wall bound) with no frame from any node
  kStopRequested,       ///< platform: SIGINT / SIGTERM
  kEstimator,           ///< estimator could not be initialised (bad parameters)
  kForeignMaster,       ///< a SYNC or NMT frame from another master on the bus
  kFramesLost,          ///< the port's receive queue overflowed (rx_overflow)
  kDuplicateNode,       ///< lock-step: two TPDO1 of one node for one SYNC (node id twice)
  kGaugeSensorFault,    ///< the gauge sent its sensor-fault value (no valid reading) or an EMCY
};

constexpr const char* fault_cause_message(FaultCause c) {
  switch (c) {
    case FaultCause::kNone: return "none";
    case FaultCause::kHeartbeatLost: return "heartbeat lost";
    case FaultCause::kNodeNotOperational: return "node left NMT operational";
    case FaultCause::kEmcy: return "emergency message (EMCY)";
    case FaultCause::kDriveFault: return "CiA 402 fault";
    case FaultCause::kDriveNotEnabled: return "drive left operation enabled";
    case FaultCause::kPdoMissing: return "feedback PDO missing past its deadline";
    case FaultCause::kGaugeStale: return "strain gauge data stale";
    case FaultCause::kControlLaw: return "control law fault";
    case FaultCause::kBusOff: return "CAN bus-off";
    case FaultCause::kBusErrorPassive: return "CAN error passive";
    case FaultCause::kInterfaceDown: return "CAN interface down";
    case FaultCause::kEnableTimeout: return "CiA 402 enable timed out";
    case FaultCause::kSendFailed: return "CAN send refused";
    case FaultCause::kPlantNotAnswering: return "plant not answering";
    case FaultCause::kStopRequested: return "stop requested (signal)";
    case FaultCause::kEstimator: return "estimator parameters unusable";
    case FaultCause::kForeignMaster: return "SYNC or NMT from another master on the bus";
    case FaultCause::kFramesLost: return "received frames lost (receive queue overflow)";
    case FaultCause::kDuplicateNode: return "two feedback PDOs for one SYNC (node id used twice)";
    case FaultCause::kGaugeSensorFault: return "strain gauge sensor fault (no valid reading)";
  }
  return "unknown";
}

struct CycleFault {
  FaultCause cause = FaultCause::kNone;
  std::uint8_t node = 0;        ///< CANopen node id (0: not node-specific)
  Fault law = Fault::kNone;     ///< kControlLaw: which
  std::uint16_t emcy_code = 0;  ///< kEmcy: error code
  std::uint64_t t_ns = 0;       ///< detection time (clock)
  std::uint64_t cycle = 0;      ///< detection cycle
};

/// The safe phase after a fault (both modes): zero torque and quick stop go out in the
/// fault cycle's command batch and in every cycle after it; the phase is complete after
/// kSafeMinCycles cycles once the drives report they left operation enabled, or once a
/// cycle got no frame from any node or the bus is gone (nothing can confirm), and after
/// kSafeMaxCycles cycles in any case. docs/hil.md "Faults".
inline constexpr std::uint64_t kSafeMinCycles = 10;
inline constexpr std::uint64_t kSafeMaxCycles = 50;

}  // namespace flexarm::fw
