// What the firmware sees of a joint drive and of the base strain gauge: their states and,
// as C++20 concepts, the operations the cycle uses (no virtual interface: the cycle is a
// template on its bus, fw/cycle_bus.hpp).
// Quantities are the raw bus integers (scales: units.hpp); the firmware converts them to
// its scalar type in firmware/include/flexarm/fw/raw_units.hpp, so nothing here needs a
// floating-point unit.
#pragma once

#include <concepts>
#include <cstdint>

#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/cia402.hpp"
#include "flexarm/hal/monitor.hpp"

namespace flexarm::hal {

struct JointDriveState {
  std::int32_t position_counts = 0;  ///< joint output angle, encoder increments (0x6064)
  std::int16_t velocity_lsb = 0;     ///< joint speed, units::kVelocityCountsPerSecPerLsb counts/s (0x2010)
  std::int16_t torque_permille = 0;  ///< measured torque, per mille of 0x6076 rated torque (0x6077)
  std::uint16_t statusword = 0;      ///< last 0x6041
  cia402::State state = cia402::State::kUnknown;
  std::uint64_t feedback_t_ns = 0;  ///< reception time of the last accepted feedback PDO
  std::uint64_t status_t_ns = 0;    ///< reception time of the last statusword
  bool has_feedback = false;        ///< at least one feedback PDO accepted
  /// Feedback may be used for control: fresh (within the deadline), heartbeat alive,
  /// node operational, drive in operation enabled.
  bool usable = false;
};

/// Age of a sample at now_ns (0 if it lies in the future).
constexpr std::uint64_t age_ns(std::uint64_t sample_t_ns, std::uint64_t now_ns) {
  return now_ns > sample_t_ns ? now_ns - sample_t_ns : 0;
}

struct StrainGaugeState {
  std::int32_t deflection_lsb = 0;  ///< base deflection, units::kDeflectionNmPerLsb nm (gauge 0x2100)
  std::uint64_t t_ns = 0;           ///< reception time of the last accepted sample
  bool has_sample = false;
  /// The last TPDO1 carried the gauge's sensor-fault value (units::kInt32Invalid): no
  /// valid reading until the next valid sample.
  bool sensor_fault = false;
  bool usable = false;  ///< fresh, heartbeat alive, node operational, no sensor fault
};

// ---------------------------------------------------------------- device concepts
// What the firmware's cycle needs of a node (fw/cycle_bus.hpp: fw::CycleBus). Models:
// canopen::CanopenJointDrive / CanopenStrainGauge (canopen_master.hpp, over any CanPort:
// the board's, SocketCAN, the memory port), the minimal model of tests/unit/cycle.

/// Any node the cycle monitors: its heartbeat (consumer 0x1016), its synchronous TPDOs
/// accepted so far (lock-step: exactly one per SYNC) and its EMCYs.
template <class N>
concept MonitoredNode = requires(const N& n) {
  { n.heartbeat() } -> std::same_as<const monitor::HeartbeatConsumer&>;
  { n.feedback_count() } -> std::convertible_to<std::uint64_t>;
  { n.emcy_count() } -> std::convertible_to<std::uint64_t>;
  { n.last_emcy() } -> std::same_as<const canopen::Emcy&>;
};

/// A joint drive. Torques are per mille of 0x6076 rated torque (units::kRatedTorque_mNm);
/// set_target_torque returns false if the value was not encodable (-32768 is reserved as
/// invalid, units::kInt16Invalid, and is sent as -32767).
template <class D>
concept JointDrive = MonitoredNode<D> && requires(D& d, const D& cd, std::uint64_t now_ns, std::int16_t torque) {
  { cd.evaluate(now_ns) } -> std::same_as<JointDriveState>;  ///< `usable` evaluated at now_ns
  { cd.latest() } -> std::same_as<const JointDriveState&>;   ///< as received, `usable` not evaluated
  { d.set_target_torque(torque) } -> std::same_as<bool>;     ///< for the next SYNC (0x6071)
  d.enable();                                                ///< towards operation enabled (2, 3, 4)
  d.disable();                                               ///< disable voltage: switch on disabled (7, 9, 10, 12)
  d.quick_stop();                                            ///< quick stop (11): the drive ramps down per 0x605A
};

/// The base strain gauge; sensor_faults(): TPDO1s with the sensor-fault value so far.
template <class G>
concept StrainGauge = MonitoredNode<G> && requires(const G& g, std::uint64_t now_ns) {
  { g.evaluate(now_ns) } -> std::same_as<StrainGaugeState>;
  { g.latest() } -> std::same_as<const StrainGaugeState&>;  ///< as received, `usable` not evaluated
  { g.sensor_faults() } -> std::convertible_to<std::uint64_t>;
};

}  // namespace flexarm::hal
