// What the firmware sees of a joint drive and of the base strain gauge. Implementations:
// canopen_master.hpp (over a CanPort), simulator doubles (plant_sim), test fakes.
// Quantities are the raw bus integers (scales: units.hpp); the firmware converts them to
// its scalar type in firmware/include/flexarm/fw/raw_units.hpp, so nothing here needs a
// floating-point unit.
#pragma once

#include <cstdint>

#include "flexarm/hal/cia402.hpp"

namespace flexarm::hal {

struct JointDriveState {
  std::int32_t position_counts = 0;  ///< joint output angle, encoder increments (0x6064)
  std::int16_t velocity_lsb = 0;     ///< joint speed, units::kVelocityCountsPerSecPerLsb counts/s (0x2010)
  std::int16_t torque_permille = 0;  ///< measured torque, per mille of 0x6076 rated torque (0x6077)
  std::uint16_t statusword = 0; ///< last 0x6041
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

class JointDrive {
 public:
  JointDrive() = default;
  JointDrive(const JointDrive&) = delete;
  JointDrive& operator=(const JointDrive&) = delete;
  JointDrive(JointDrive&&) = delete;
  JointDrive& operator=(JointDrive&&) = delete;
  virtual ~JointDrive() = default;

  /// The latest state with the reception times; `usable` evaluated at now_ns.
  [[nodiscard]] virtual JointDriveState state(std::uint64_t now_ns) const = 0;
  /// Target torque for the next SYNC (0x6071), per mille of 0x6076 rated torque
  /// (units::kRatedTorque_mNm). Returns false if it was not encodable: -32768 is
  /// reserved as invalid (units::kInt16Invalid) and is sent as -32767.
  virtual bool set_target_torque(std::int16_t torque_permille) = 0;
  virtual void enable() = 0;      ///< towards operation enabled (2, 3, 4)
  virtual void disable() = 0;     ///< disable voltage: switch on disabled (7, 9, 10, 12)
  virtual void quick_stop() = 0;  ///< quick stop (11): the drive ramps down per 0x605A
  virtual void set_halt(bool halt) = 0;  ///< controlword bit 8; no state change
  virtual void fault_reset() = 0;  ///< one rising edge of controlword bit 7 (15)
};

struct StrainGaugeState {
  std::int32_t deflection_lsb = 0;  ///< base deflection, units::kDeflectionNmPerLsb nm (gauge 0x2100)
  std::uint64_t t_ns = 0;     ///< reception time of the last accepted sample
  bool has_sample = false;
  /// The last TPDO1 carried the gauge's sensor-fault value (units::kInt32Invalid): no
  /// valid reading until the next valid sample.
  bool sensor_fault = false;
  bool usable = false;        ///< fresh, heartbeat alive, node operational, no sensor fault
};

class StrainGauge {
 public:
  StrainGauge() = default;
  StrainGauge(const StrainGauge&) = delete;
  StrainGauge& operator=(const StrainGauge&) = delete;
  StrainGauge(StrainGauge&&) = delete;
  StrainGauge& operator=(StrainGauge&&) = delete;
  virtual ~StrainGauge() = default;
  [[nodiscard]] virtual StrainGaugeState state(std::uint64_t now_ns) const = 0;
};

}  // namespace flexarm::hal
