// What the firmware sees of a joint drive and of the base strain gauge. Implementations:
// canopen_master.hpp (over a CanPort), simulator doubles (plant_sim), test fakes.
#pragma once

#include <cstdint>

#include "flexarm/hal/cia402.hpp"

namespace flexarm::hal {

struct JointDriveState {
  double position_rad = 0.0;    ///< joint output angle (0x6064)
  double velocity_rad_s = 0.0;  ///< (0x2010)
  double torque_Nm = 0.0;       ///< measured torque (0x6077)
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
  /// Target torque for the next SYNC. Returns false if it was clamped to the encodable
  /// range (+-0.32767 Nm, units::kRatedTorque_mNm) or not finite (then 0 is sent).
  virtual bool set_target_torque(double torque_Nm) = 0;
  virtual void enable() = 0;      ///< towards operation enabled (2, 3, 4)
  virtual void disable() = 0;     ///< disable voltage: switch on disabled (7, 9, 10, 12)
  virtual void quick_stop() = 0;  ///< quick stop (11): the drive ramps down per 0x605A
  virtual void set_halt(bool halt) = 0;  ///< controlword bit 8; no state change
  virtual void fault_reset() = 0;  ///< one rising edge of controlword bit 7 (15)
};

struct StrainGaugeState {
  double deflection_m = 0.0;  ///< base deflection (gauge 0x2100)
  std::uint64_t t_ns = 0;     ///< reception time of the last accepted sample
  bool has_sample = false;
  bool usable = false;        ///< fresh, heartbeat alive, node operational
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
