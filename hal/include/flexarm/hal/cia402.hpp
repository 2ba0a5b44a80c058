// CiA 402 (IEC 61800-7-201) power drive state machine: statusword / controlword codecs,
// the drive side (what a drive does with a controlword; used by the drive emulator in
// plant_sim and the tests) and the master side (which controlword to send to reach a
// goal). Pure functions plus small explicit state structs.
#pragma once

#include <cstdint>

namespace flexarm::hal::cia402 {

// ---------------------------------------------------------------- objects
// (the object indices: flexarm/hal/od_index.hpp)
inline constexpr std::int8_t kModeCyclicSyncTorque = 10;  ///< 0x6060 value "cst"
/// 0x6502 supported drive modes: bit 9 = cst.
inline constexpr std::uint32_t kSupportedModesCst = 1u << 9;
/// 0x605A quick stop option: 2 = slow down on quick stop ramp, then switch on disabled.
inline constexpr std::int16_t kQuickStopOptionDefault = 2;
/// 0x6007 abort connection option: 1 = fault (drive latches a fault on heartbeat loss or
/// RPDO deadline; the master must fault-reset after the link is back).
inline constexpr std::int16_t kAbortConnectionFault = 1;

// ---------------------------------------------------------------- states
enum class State : std::uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
  kUnknown,  ///< statusword pattern the standard does not define
};
const char* name(State s);

/// Statusword bits (0x6041).
namespace sw {
inline constexpr std::uint16_t kReadyToSwitchOn = 1u << 0;
inline constexpr std::uint16_t kSwitchedOn = 1u << 1;
inline constexpr std::uint16_t kOperationEnabled = 1u << 2;
inline constexpr std::uint16_t kFault = 1u << 3;
inline constexpr std::uint16_t kVoltageEnabled = 1u << 4;
inline constexpr std::uint16_t kQuickStop = 1u << 5;  ///< 0 = quick stop active
inline constexpr std::uint16_t kSwitchOnDisabled = 1u << 6;
inline constexpr std::uint16_t kWarning = 1u << 7;
inline constexpr std::uint16_t kRemote = 1u << 9;
inline constexpr std::uint16_t kTargetReached = 1u << 10;
inline constexpr std::uint16_t kInternalLimit = 1u << 11;
}  // namespace sw

/// Controlword bits (0x6040).
namespace cw {
inline constexpr std::uint16_t kSwitchOn = 1u << 0;
inline constexpr std::uint16_t kEnableVoltage = 1u << 1;
inline constexpr std::uint16_t kQuickStop = 1u << 2;  ///< 0 = quick stop
inline constexpr std::uint16_t kEnableOperation = 1u << 3;
inline constexpr std::uint16_t kFaultReset = 1u << 7;  ///< rising edge
inline constexpr std::uint16_t kHalt = 1u << 8;
}  // namespace cw

/// State from a statusword: masks 0x4F / 0x6F of CiA 402 Table "state coding".
State decode_statusword(std::uint16_t statusword);
/// The state bits of a statusword for s (voltage-enabled, remote etc. added by caller).
std::uint16_t statusword_bits(State s);

// ---------------------------------------------------------------- commands
enum class Command : std::uint8_t {
  kShutdown,         ///< 0b0xx110: transitions 2, 6, 8
  kSwitchOn,         ///< 0b0x0111: 3 (also "disable operation", 5)
  kEnableOperation,  ///< 0b0x1111: 4, 16; from ready to switch on 3+4
  kDisableVoltage,   ///< 0bxxxx0x: 7, 9, 10, 12
  kQuickStop,        ///< 0bxxx01x: 7, 10, 11
};
/// The command coded in bits 0-3 (bit 7 edge is handled by the state machine).
Command decode_controlword(std::uint16_t controlword);
/// Canonical controlword for a command (bits 7 and 8 clear).
constexpr std::uint16_t controlword_for(Command c) {
  switch (c) {
    case Command::kShutdown: return 0x0006;
    case Command::kSwitchOn: return 0x0007;
    case Command::kEnableOperation: return 0x000F;
    case Command::kDisableVoltage: return 0x0000;
    case Command::kQuickStop: return 0x0002;
  }
  return 0;
}

/// Transition function of the drive state machine for a command (no fault-reset edge,
/// no internal events). quick_stop_option is 0x605A (5..8: stay in quick stop active).
State next_state(State s, Command c, std::int16_t quick_stop_option);

// ---------------------------------------------------------------- drive side
/// What a drive does: controlword reception, internal events (init done, fault, fault
/// reaction done, quick stop ramp done). Halt (bit 8) does not change the state.
struct DriveStateMachine {
  State state = State::kNotReadyToSwitchOn;
  std::uint16_t last_controlword = 0;
  std::int16_t quick_stop_option = kQuickStopOptionDefault;

  void on_controlword(std::uint16_t controlword);
  void on_init_complete();        ///< transition 1 (automatic)
  void on_fault();                ///< transition 13 (from any state)
  void on_fault_reaction_done();  ///< transition 14 (automatic)
  void on_quick_stop_done();      ///< transition 12 (automatic, options 1..4)
  [[nodiscard]] std::uint16_t statusword() const;
  /// The power stage follows the target torque only in operation enabled without halt.
  [[nodiscard]] bool follows_target() const;
  [[nodiscard]] bool halted() const;
};

// ---------------------------------------------------------------- master side
enum class Goal : std::uint8_t { kDisabled, kEnabled, kQuickStop };

/// Which controlword to send each cycle to drive a drive towards a goal. Fault reset is
/// edge-triggered: request_fault_reset() makes the next controlwords 0x00 (if bit 7 was
/// high) then one 0x80, never a held bit 7.
struct MasterStateMachine {
  Goal goal = Goal::kDisabled;
  bool halt = false;  ///< bit 8, independent of the goal (no state change on the drive)
  bool fault_reset_pending = false;
  std::uint16_t last_controlword = 0;

  void request_fault_reset() { fault_reset_pending = true; }
  friend constexpr bool operator==(const MasterStateMachine&, const MasterStateMachine&) = default;
  /// The controlword for this cycle, given the drive's last reported state. Inline: the
  /// master's command batch calls it for every drive every cycle.
  constexpr std::uint16_t next_controlword(State drive_state) {
    std::uint16_t c = 0;
    if (drive_state == State::kFault) {
      if (fault_reset_pending && (last_controlword & cw::kFaultReset) == 0) {
        c = cw::kFaultReset;  // the rising edge
        fault_reset_pending = false;
      } else {
        c = controlword_for(Command::kDisableVoltage);  // bit 7 low: arm the next edge
      }
    } else {
      fault_reset_pending = false;  // a reset request only applies to a reported fault
      switch (goal) {
        case Goal::kDisabled: c = controlword_for(Command::kDisableVoltage); break;
        case Goal::kQuickStop: c = controlword_for(Command::kQuickStop); break;
        case Goal::kEnabled:
          switch (drive_state) {
            case State::kSwitchOnDisabled: c = controlword_for(Command::kShutdown); break;
            case State::kReadyToSwitchOn: c = controlword_for(Command::kSwitchOn); break;
            case State::kSwitchedOn:
            case State::kOperationEnabled:
            case State::kQuickStopActive: c = controlword_for(Command::kEnableOperation); break;
            default: c = controlword_for(Command::kDisableVoltage); break;
          }
          break;
      }
      if (halt) c = static_cast<std::uint16_t>(c | cw::kHalt);
    }
    last_controlword = c;
    return c;
  }
};

}  // namespace flexarm::hal::cia402
