// Start-up sequencer against scripted fake drives: boot wait, SDO configuration with
// read-back, NMT start; a refusing drive names node and step; SDO timeout on the
// injected clock.
#include <gtest/gtest.h>

#include "rig.hpp"

using namespace flexarm;
using namespace flexarm::test;

TEST(Startup, ConfiguresEveryDriveAndStarts) {
  Rig r;
  fw::Startup s(r.cycle.master(), r.sp);
  ASSERT_EQ(r.startup(s), fw::Startup::Status::kDone) << fw::step_name(s.error().step);
  EXPECT_EQ(s.sdo_transfers(), 3u * 5u * 2u + 2u);
  for (std::size_t i = 0; i < 3; ++i) {
    auto& od = r.bus.nodes[i].od;
    EXPECT_EQ((od[{0x6060, 0}]), 10u);
    EXPECT_EQ((od[{0x6072, 0}]), 30000u);
    EXPECT_EQ((od[{0x1016, 1}]), 0x007F00FAu);
    EXPECT_EQ((od[{0x1400, 5}]), 3u);
    EXPECT_EQ((od[{0x6007, 0}]), 3u);
    EXPECT_EQ(r.bus.nodes[i].nmt, co::NmtState::kOperational);
  }
  EXPECT_EQ((r.bus.nodes[3].od[{0x1017, 0}]), 100u);
  // Order on the bus: first SDO request goes to node 1, 0x6060; NMT start is last.
  std::size_t first_sdo = 0;
  while (co::classify(r.bus.log[first_sdo].id).kind != co::CobKind::kSdoRx) ++first_sdo;
  EXPECT_EQ(r.bus.log[first_sdo].id, 0x601u);
  EXPECT_EQ(r.bus.log[first_sdo].data[1], 0x60);
  EXPECT_EQ(r.bus.log[first_sdo].data[2], 0x60);
  EXPECT_EQ(r.bus.log.back().id, 0x000u);
  EXPECT_EQ(r.bus.log.back().data[0], 0x01);
}

TEST(Startup, RefusedWriteNamesNodeAndStep) {
  Rig r;
  r.bus.nodes[1].refuse_index = 0x6007;
  fw::Startup s(r.cycle.master(), r.sp);
  ASSERT_EQ(r.startup(s), fw::Startup::Status::kFailed);
  EXPECT_EQ(s.error().node, 2);
  EXPECT_EQ(s.error().step, fw::Step::kWriteAbortOption);
  EXPECT_EQ(s.error().error, fw::StepError::kSdoAbort);
  EXPECT_EQ(s.error().abort_code, 0x06090030u);
  EXPECT_STREQ(fw::step_name(s.error().step), "SDO write 0x6007:00 abort connection option = 3");
  // No NMT start was sent.
  for (const auto& f : r.bus.log) EXPECT_NE(f.id, 0x000u);
}

TEST(Startup, ReadBackMismatch) {
  Rig r;
  r.bus.nodes[2].corrupt_index = 0x6072;
  fw::Startup s(r.cycle.master(), r.sp);
  ASSERT_EQ(r.startup(s), fw::Startup::Status::kFailed);
  EXPECT_EQ(s.error().node, 3);
  EXPECT_EQ(s.error().step, fw::Step::kReadBack);
  EXPECT_EQ(s.error().index, 0x6072);
  EXPECT_EQ(s.error().error, fw::StepError::kMismatch);
  EXPECT_EQ(s.error().readback, 30001u);
}

TEST(Startup, SdoTimeoutOnInjectedClock) {
  Rig r;
  r.bus.nodes[0].sdo_mute = true;
  fw::Startup s(r.cycle.master(), r.sp);
  const std::uint64_t t0 = r.clock.now_ns();
  ASSERT_EQ(r.startup(s), fw::Startup::Status::kFailed);
  EXPECT_EQ(s.error().node, 1);
  EXPECT_EQ(s.error().step, fw::Step::kWriteMode);
  EXPECT_EQ(s.error().error, fw::StepError::kSdoTimeout);
  EXPECT_EQ(s.error().t_ns - t0, 50 * kMs);  // client timeout 50 ms (0.25 ms poll steps)
}

TEST(Startup, MissingNodeTimesOut) {
  Rig r;
  r.bus.nodes[3].silent = true;
  fw::Startup s(r.cycle.master(), r.sp);
  const std::uint64_t t0 = r.clock.now_ns();
  ASSERT_EQ(r.startup(s, 100000), fw::Startup::Status::kFailed);
  EXPECT_EQ(s.error().node, 4);
  EXPECT_EQ(s.error().step, fw::Step::kWaitBoot);
  EXPECT_EQ(s.error().t_ns - t0, 5000 * kMs + kMs / 4);
}

// One source for the torque limit (issue 12): the law's limit and the drives' 0x6072.
TEST(Startup, MaxTorqueObjectFollowsTheTorqueLimit) {
  EXPECT_EQ(fw::max_torque_permille_for(0.3), 30000);  // 0.3 Nm / 1e-5 Nm per LSB
  EXPECT_EQ(fw::max_torque_permille_for(0.2), 20000);
  EXPECT_EQ(fw::max_torque_permille_for(1.0), 32767);  // saturated to the object's range
  EXPECT_EQ(fw::max_torque_permille_for(-1.0), 0);
  EXPECT_EQ(fw::StartupParams{}.max_torque_permille, fw::max_torque_permille_for(fw::kTorqueLimit_Nm));
  EXPECT_EQ(fw::to_double(fw::ControlParams<double>{}.torque_limit_Nm), fw::kTorqueLimit_Nm);
}
