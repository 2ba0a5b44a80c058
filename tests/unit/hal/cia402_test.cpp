// CiA 402 power state machine, table-driven from the standard's state/transition table
// (IEC 61800-7-201 / CiA 402-2, "Device control": states by statusword mask, commands
// by controlword bits 7,3,2,1,0, transitions 0..16).
#include <gtest/gtest.h>

#include "flexarm/hal/cia402.hpp"

using namespace flexarm::hal::cia402;

TEST(Cia402, StatuswordDecodingTable) {
  struct Row {
    std::uint16_t sw;
    State s;
  };
  const Row rows[] = {
      {0x0000, State::kNotReadyToSwitchOn},   // xxxx xxxx x0xx 0000
      {0x0040, State::kSwitchOnDisabled},     // x1xx 0000
      {0x0060, State::kSwitchOnDisabled},     // bit 5 is don't care
      {0x0021, State::kReadyToSwitchOn},      // x01x 0001
      {0x0031, State::kReadyToSwitchOn},      // voltage enabled is don't care
      {0x0023, State::kSwitchedOn},           // x01x 0011
      {0x0027, State::kOperationEnabled},     // x01x 0111
      {0x0637, State::kOperationEnabled},     // + remote, target reached, voltage
      {0x0007, State::kQuickStopActive},      // x00x 0111
      {0x000F, State::kFaultReactionActive},  // x0xx 1111
      {0x0008, State::kFault},                // x0xx 1000
      {0x0028, State::kFault},
      {0x0001, State::kUnknown},  // x00x 0001: not defined
      {0x0041, State::kUnknown},
  };
  for (const auto& r : rows) EXPECT_EQ(decode_statusword(r.sw), r.s) << std::hex << r.sw;
  for (State s : {State::kNotReadyToSwitchOn, State::kSwitchOnDisabled, State::kReadyToSwitchOn, State::kSwitchedOn,
                  State::kOperationEnabled, State::kQuickStopActive, State::kFaultReactionActive, State::kFault}) {
    EXPECT_EQ(decode_statusword(statusword_bits(s)), s) << name(s);
  }
}

TEST(Cia402, ControlwordCommandTable) {
  struct Row {
    std::uint16_t cw;
    Command c;
  };
  const Row rows[] = {
      {0x0006, Command::kShutdown},        {0x000E, Command::kShutdown},
      {0x0007, Command::kSwitchOn},        {0x000F, Command::kEnableOperation},
      {0x0000, Command::kDisableVoltage},  {0x000D, Command::kDisableVoltage},
      {0x0002, Command::kQuickStop},       {0x000B, Command::kQuickStop},
      {0x010F, Command::kEnableOperation},  // halt does not change the command
  };
  for (const auto& r : rows) EXPECT_EQ(decode_controlword(r.cw), r.c) << std::hex << r.cw;
  EXPECT_EQ(controlword_for(Command::kShutdown), 0x06);
  EXPECT_EQ(controlword_for(Command::kSwitchOn), 0x07);
  EXPECT_EQ(controlword_for(Command::kEnableOperation), 0x0F);
  EXPECT_EQ(controlword_for(Command::kDisableVoltage), 0x00);
  EXPECT_EQ(controlword_for(Command::kQuickStop), 0x02);
}

// Every (state, controlword) pair of the standard's transition list, plus the pairs that
// must not change the state.
TEST(Cia402, TransitionTable) {
  using S = State;
  struct Row {
    int transition;
    S from;
    std::uint16_t cw;
    S to;
  };
  const Row rows[] = {
      {2, S::kSwitchOnDisabled, 0x06, S::kReadyToSwitchOn},
      {3, S::kReadyToSwitchOn, 0x07, S::kSwitchedOn},
      {34, S::kReadyToSwitchOn, 0x0F, S::kOperationEnabled},  // 3 + 4
      {4, S::kSwitchedOn, 0x0F, S::kOperationEnabled},
      {5, S::kOperationEnabled, 0x07, S::kSwitchedOn},
      {6, S::kSwitchedOn, 0x06, S::kReadyToSwitchOn},
      {7, S::kReadyToSwitchOn, 0x00, S::kSwitchOnDisabled},
      {7, S::kReadyToSwitchOn, 0x02, S::kSwitchOnDisabled},
      {8, S::kOperationEnabled, 0x06, S::kReadyToSwitchOn},
      {9, S::kOperationEnabled, 0x00, S::kSwitchOnDisabled},
      {10, S::kSwitchedOn, 0x00, S::kSwitchOnDisabled},
      {10, S::kSwitchedOn, 0x02, S::kSwitchOnDisabled},
      {11, S::kOperationEnabled, 0x02, S::kQuickStopActive},
      {12, S::kQuickStopActive, 0x00, S::kSwitchOnDisabled},
      // no transition
      {-1, S::kSwitchOnDisabled, 0x07, S::kSwitchOnDisabled},
      {-1, S::kSwitchOnDisabled, 0x0F, S::kSwitchOnDisabled},
      {-1, S::kSwitchedOn, 0x07, S::kSwitchedOn},
      {-1, S::kOperationEnabled, 0x0F, S::kOperationEnabled},
      {-1, S::kOperationEnabled, 0x010F, S::kOperationEnabled},  // halt: no state change
      {-1, S::kQuickStopActive, 0x0F, S::kQuickStopActive},      // option 2: no transition 16
      {-1, S::kQuickStopActive, 0x06, S::kQuickStopActive},
      {-1, S::kFault, 0x0F, S::kFault},
      {-1, S::kFault, 0x00, S::kFault},
      {-1, S::kFaultReactionActive, 0x0F, S::kFaultReactionActive},
      {-1, S::kNotReadyToSwitchOn, 0x06, S::kNotReadyToSwitchOn},
  };
  for (const auto& r : rows) {
    DriveStateMachine m{};
    m.state = r.from;
    m.on_controlword(r.cw);
    EXPECT_EQ(m.state, r.to) << "transition " << r.transition << " from " << name(r.from) << " cw " << std::hex << r.cw;
  }
}

TEST(Cia402, Transition16OnlyWithStayingQuickStopOption) {
  DriveStateMachine m{};
  m.quick_stop_option = 6;  // 0x605A = 6: stay in quick stop active
  m.state = State::kQuickStopActive;
  m.on_quick_stop_done();
  EXPECT_EQ(m.state, State::kQuickStopActive);
  m.on_controlword(0x0F);
  EXPECT_EQ(m.state, State::kOperationEnabled);  // 16
  m.quick_stop_option = 2;
  m.on_controlword(0x02);
  EXPECT_EQ(m.state, State::kQuickStopActive);
  m.on_quick_stop_done();
  EXPECT_EQ(m.state, State::kSwitchOnDisabled);  // 12 automatic after the ramp
}

TEST(Cia402, InternalTransitions013to15) {
  DriveStateMachine m{};
  EXPECT_EQ(m.state, State::kNotReadyToSwitchOn);  // 0
  m.on_init_complete();
  EXPECT_EQ(m.state, State::kSwitchOnDisabled);  // 1
  m.on_controlword(0x06);
  m.on_controlword(0x0F);
  ASSERT_EQ(m.state, State::kOperationEnabled);
  EXPECT_TRUE(m.follows_target());
  m.on_fault();
  EXPECT_EQ(m.state, State::kFaultReactionActive);  // 13
  EXPECT_FALSE(m.follows_target());
  m.on_fault_reaction_done();
  EXPECT_EQ(m.state, State::kFault);  // 14
  EXPECT_EQ(decode_statusword(m.statusword()), State::kFault);
}

TEST(Cia402, FaultResetIsEdgeTriggered) {
  DriveStateMachine m{};
  m.state = State::kFault;
  m.last_controlword = 0x80;  // bit 7 already high when the fault appeared
  m.on_controlword(0x80);
  EXPECT_EQ(m.state, State::kFault);  // level, not edge
  m.on_controlword(0x00);
  EXPECT_EQ(m.state, State::kFault);
  m.on_controlword(0x80);
  EXPECT_EQ(m.state, State::kSwitchOnDisabled);  // 15 on the rising edge
}

TEST(Cia402, HaltDistinctFromQuickStop) {
  DriveStateMachine m{};
  m.state = State::kOperationEnabled;
  m.on_controlword(0x010F);
  EXPECT_EQ(m.state, State::kOperationEnabled);
  EXPECT_TRUE(m.halted());
  EXPECT_FALSE(m.follows_target());
  m.on_controlword(0x000F);
  EXPECT_TRUE(m.follows_target());
  m.on_controlword(0x000B);  // quick stop: bit 2 low
  EXPECT_EQ(m.state, State::kQuickStopActive);
  EXPECT_EQ(m.statusword() & sw::kQuickStop, 0);  // statusword bit 5 low = quick stop
}

TEST(Cia402, MasterEnablesThroughTheSequence) {
  MasterStateMachine master{};
  DriveStateMachine drive{};
  drive.on_init_complete();
  master.goal = Goal::kEnabled;
  std::uint16_t seen[4]{};
  for (auto& c : seen) {
    c = master.next_controlword(decode_statusword(drive.statusword()));
    drive.on_controlword(c);
  }
  EXPECT_EQ(seen[0], 0x06);
  EXPECT_EQ(seen[1], 0x07);
  EXPECT_EQ(seen[2], 0x0F);
  EXPECT_EQ(seen[3], 0x0F);
  EXPECT_EQ(drive.state, State::kOperationEnabled);
  master.halt = true;
  EXPECT_EQ(master.next_controlword(State::kOperationEnabled), 0x010F);
  master.halt = false;
  master.goal = Goal::kQuickStop;
  EXPECT_EQ(master.next_controlword(State::kOperationEnabled), 0x02);
  master.goal = Goal::kDisabled;
  EXPECT_EQ(master.next_controlword(State::kQuickStopActive), 0x00);
}

TEST(Cia402, MasterFaultResetSendsOneEdge) {
  MasterStateMachine master{};
  master.goal = Goal::kEnabled;
  EXPECT_EQ(master.next_controlword(State::kFault), 0x00);  // no request: hold low
  master.request_fault_reset();
  EXPECT_EQ(master.next_controlword(State::kFault), 0x80);  // edge
  EXPECT_EQ(master.next_controlword(State::kFault), 0x00);  // not held high
  EXPECT_EQ(master.next_controlword(State::kFault), 0x00);  // one edge per request
  // Request while bit 7 was high: first low, then the edge.
  master.last_controlword = 0x80;
  master.request_fault_reset();
  EXPECT_EQ(master.next_controlword(State::kFault), 0x00);
  EXPECT_EQ(master.next_controlword(State::kFault), 0x80);
  // Fault cleared: continue towards the goal.
  EXPECT_EQ(master.next_controlword(State::kSwitchOnDisabled), 0x06);
}
