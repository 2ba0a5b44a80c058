#include "flexarm/hal/cia402.hpp"

namespace flexarm::hal::cia402 {

const char* name(State s) {
  switch (s) {
    case State::kNotReadyToSwitchOn: return "not ready to switch on";
    case State::kSwitchOnDisabled: return "switch on disabled";
    case State::kReadyToSwitchOn: return "ready to switch on";
    case State::kSwitchedOn: return "switched on";
    case State::kOperationEnabled: return "operation enabled";
    case State::kQuickStopActive: return "quick stop active";
    case State::kFaultReactionActive: return "fault reaction active";
    case State::kFault: return "fault";
    case State::kUnknown: return "unknown";
  }
  return "unknown";
}

State decode_statusword(std::uint16_t s) {
  const unsigned m4f = s & 0x4Fu;
  const unsigned m6f = s & 0x6Fu;
  if (m4f == 0x00) return State::kNotReadyToSwitchOn;
  if (m4f == 0x40) return State::kSwitchOnDisabled;
  if (m6f == 0x21) return State::kReadyToSwitchOn;
  if (m6f == 0x23) return State::kSwitchedOn;
  if (m6f == 0x27) return State::kOperationEnabled;
  if (m6f == 0x07) return State::kQuickStopActive;
  if (m4f == 0x0F) return State::kFaultReactionActive;
  if (m4f == 0x08) return State::kFault;
  return State::kUnknown;
}

std::uint16_t statusword_bits(State s) {
  switch (s) {
    case State::kNotReadyToSwitchOn: return 0x0000;
    case State::kSwitchOnDisabled: return 0x0040;
    case State::kReadyToSwitchOn: return 0x0021;
    case State::kSwitchedOn: return 0x0023;
    case State::kOperationEnabled: return 0x0027;
    case State::kQuickStopActive: return 0x0007;
    case State::kFaultReactionActive: return 0x000F;
    case State::kFault: return 0x0008;
    case State::kUnknown: return 0x0000;
  }
  return 0;
}

Command decode_controlword(std::uint16_t c) {
  if ((c & cw::kEnableVoltage) == 0) return Command::kDisableVoltage;
  if ((c & cw::kQuickStop) == 0) return Command::kQuickStop;
  if ((c & cw::kSwitchOn) == 0) return Command::kShutdown;
  if ((c & cw::kEnableOperation) == 0) return Command::kSwitchOn;
  return Command::kEnableOperation;
}

State next_state(State s, Command c, std::int16_t quick_stop_option) {
  using C = Command;
  using S = State;
  switch (s) {
    case S::kSwitchOnDisabled: return c == C::kShutdown ? S::kReadyToSwitchOn : s;  // 2
    case S::kReadyToSwitchOn:
      if (c == C::kSwitchOn) return S::kSwitchedOn;                                    // 3
      if (c == C::kEnableOperation) return S::kOperationEnabled;                       // 3 + 4
      if (c == C::kDisableVoltage || c == C::kQuickStop) return S::kSwitchOnDisabled;  // 7
      return s;
    case S::kSwitchedOn:
      if (c == C::kEnableOperation) return S::kOperationEnabled;                       // 4
      if (c == C::kShutdown) return S::kReadyToSwitchOn;                               // 6
      if (c == C::kDisableVoltage || c == C::kQuickStop) return S::kSwitchOnDisabled;  // 10
      return s;
    case S::kOperationEnabled:
      if (c == C::kSwitchOn) return S::kSwitchedOn;              // 5
      if (c == C::kShutdown) return S::kReadyToSwitchOn;         // 8
      if (c == C::kDisableVoltage) return S::kSwitchOnDisabled;  // 9
      if (c == C::kQuickStop) return S::kQuickStopActive;        // 11
      return s;
    case S::kQuickStopActive:
      if (c == C::kDisableVoltage) return S::kSwitchOnDisabled;  // 12
      if (c == C::kEnableOperation && quick_stop_option >= 5 && quick_stop_option <= 8) {
        return S::kOperationEnabled;  // 16
      }
      return s;
    case S::kNotReadyToSwitchOn:   // leaves by transition 1 only
    case S::kFaultReactionActive:  // leaves by transition 14 only
    case S::kFault:                // leaves by transition 15 (fault reset edge) only
    case S::kUnknown: return s;
  }
  return s;
}

// ---- drive side
void DriveStateMachine::on_controlword(std::uint16_t c) {
  const bool reset_edge = (c & cw::kFaultReset) != 0 && (last_controlword & cw::kFaultReset) == 0;
  last_controlword = c;
  if (state == State::kFault) {
    if (reset_edge) state = State::kSwitchOnDisabled;  // 15
    return;
  }
  state = next_state(state, decode_controlword(c), quick_stop_option);
}
void DriveStateMachine::on_init_complete() {
  if (state == State::kNotReadyToSwitchOn) state = State::kSwitchOnDisabled;
}
void DriveStateMachine::on_fault() {
  if (state != State::kFault) state = State::kFaultReactionActive;
}
void DriveStateMachine::on_fault_reaction_done() {
  if (state == State::kFaultReactionActive) state = State::kFault;
}
void DriveStateMachine::on_quick_stop_done() {
  const bool stays = quick_stop_option >= 5 && quick_stop_option <= 8;
  if (state == State::kQuickStopActive && !stays) state = State::kSwitchOnDisabled;
}
std::uint16_t DriveStateMachine::statusword() const {
  std::uint16_t s = statusword_bits(state);
  // Voltage enabled while the power stage may be energised; remote: controlled over CAN.
  if (state == State::kSwitchedOn || state == State::kOperationEnabled || state == State::kQuickStopActive ||
      state == State::kFaultReactionActive) {
    s = static_cast<std::uint16_t>(s | sw::kVoltageEnabled);
  }
  return static_cast<std::uint16_t>(s | sw::kRemote);
}
bool DriveStateMachine::follows_target() const { return state == State::kOperationEnabled && !halted(); }
bool DriveStateMachine::halted() const {
  return state == State::kOperationEnabled && (last_controlword & cw::kHalt) != 0;
}

}  // namespace flexarm::hal::cia402
