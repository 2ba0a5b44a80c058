// The master's transmit path against a reference model of the code before branch q9tx, on
// random histories (docs/cross.md "q9tx"): the SYNC and heartbeat frames kept built
// (only the counter / state byte written), the command batch kept built per layout (only
// the torques and controlwords written), and the steady controlword, whose CiA 402 choice
// is skipped while nothing it reads changed. Every frame of every batch must equal the
// reference's: one frame built from scratch per message, the controlword chosen in every
// cycle.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "flexarm/hal/canopen_master.hpp"
#include "flexarm/hal/memory_can_port.hpp"
#include "flexarm/hal/units.hpp"

namespace co = flexarm::hal::canopen;
namespace pdo = flexarm::hal::pdo;
namespace cia402 = flexarm::hal::cia402;
using flexarm::hal::CanFrame;
using flexarm::hal::ManualClock;
using flexarm::hal::MemoryCanPort;

namespace {
constexpr std::uint64_t kMs = 1'000'000;

/// One drive's command frames as CanopenJointDrive::cycle_frames built them on main
/// 06f0451: RPDO1 always, the controlword chosen every cycle, RPDO2 when due.
struct RefDrive {
  co::NodeId node = 0;
  cia402::MasterStateMachine sm{};
  cia402::State state = cia402::State::kUnknown;  ///< as JointDriveState starts
  std::uint16_t sent = 0;
  std::uint64_t sent_t_ns = 0;
  bool sent_once = false;

  static bool settled(cia402::Goal g, cia402::State s) {
    switch (g) {
      case cia402::Goal::kEnabled: return s == cia402::State::kOperationEnabled;
      case cia402::Goal::kDisabled: return s == cia402::State::kSwitchOnDisabled;
      case cia402::Goal::kQuickStop:
        return s == cia402::State::kQuickStopActive || s == cia402::State::kSwitchOnDisabled;
    }
    return false;
  }
  /// room: the frames cycle_frames may write (2 in the master's batch).
  void frames(std::int16_t torque, std::uint64_t now_ns, std::vector<CanFrame>& out, std::size_t room = 2) {
    if (room > 0) out.push_back(pdo::encode(node, pdo::TorqueCommand{torque}));
    const std::uint16_t c = sm.next_controlword(state);
    const std::uint64_t since = now_ns - sent_t_ns;
    const bool due = !sent_once || c != sent || sm.goal == cia402::Goal::kQuickStop ||
                     (!settled(sm.goal, state) && since >= co::kControlwordRetry_ns) ||
                     since >= co::kStatusEventTimer_ms * co::kNsPerMs;
    if (due && room > 1) {
      out.push_back(pdo::encode(node, pdo::Control{c}));
      sent = c;
      sent_t_ns = now_ns;
      sent_once = true;
    }
  }
};

std::uint16_t statusword_of(cia402::State s) {
  cia402::DriveStateMachine d{};
  d.state = s;
  return d.statusword();
}

struct History {
  ManualClock clock;
  MemoryCanPort<256> port{clock};
  co::Master master{port};
  co::SyncProducer ref_sync{};
  flexarm::hal::monitor::HeartbeatProducer ref_hb{};
  std::array<RefDrive, co::kDriveCount> ref{};
  std::mt19937 rng;
  std::uint64_t frames_compared = 0;
  std::uint64_t rpdo2_compared = 0;

  explicit History(std::uint32_t seed) : rng(seed) {
    ref_hb.node = co::kMasterNodeId;
    for (std::size_t i = 0; i < co::kDriveCount; ++i) ref[i].node = co::kDriveNodeIds[i];
  }
  std::uint32_t pick(std::uint32_t n) { return std::uniform_int_distribution<std::uint32_t>(0, n - 1)(rng); }

  /// Something the controlword choice reads changes (or not), at random.
  void perturb() {
    const std::size_t i = pick(co::kDriveCount);
    auto& d = master.drive(i);
    switch (pick(24)) {
      case 0:
        d.enable();
        ref[i].sm.goal = cia402::Goal::kEnabled;
        break;
      case 1:
        d.disable();
        ref[i].sm.goal = cia402::Goal::kDisabled;
        break;
      case 2:
        d.quick_stop();
        ref[i].sm.goal = cia402::Goal::kQuickStop;
        break;
      case 3: {
        const bool h = pick(2) == 1;
        d.set_halt(h);
        ref[i].sm.halt = h;
        break;
      }
      case 4:
        d.fault_reset();
        ref[i].sm.request_fault_reset();
        break;
      case 5:
      case 6:
      case 7: {  // the drive reports a state (often the one it had: a status refresh)
        const auto s = pick(3) == 0 ? static_cast<cia402::State>(pick(9)) : ref[i].state;
        const std::uint16_t sw = s == cia402::State::kUnknown ? std::uint16_t{0x0F0F} : statusword_of(s);
        ASSERT_TRUE(port.inject(pdo::encode(co::kDriveNodeIds[i], pdo::Status{sw})));
        ref[i].state = cia402::decode_statusword(sw);
        break;
      }
      default: break;  // most cycles: nothing changes
    }
  }
  void step() {
    // Time: mostly the 1 ms grid; sometimes a gap (up to 120 ms: past both resend
    // times), the same time again, or a step back.
    const std::uint32_t r = pick(100);
    std::uint64_t t = clock.now_ns();
    if (r < 80)
      t += kMs;
    else if (r < 92)
      t += pick(120) * kMs + pick(1000);
    else if (r < 97)
      t += 0;
    else if (t > 5 * kMs)
      t -= pick(5) * kMs;
    clock.set_ns(t);
    for (int k = 0; k < 2; ++k) perturb();
    master.receive();
    std::vector<CanFrame> want;
    if (const auto s = ref_sync.poll(t)) want.push_back(*s);
    if (const auto h = ref_hb.poll(co::NmtState::kOperational, t)) want.push_back(*h);
    const std::size_t sync_batch = want.size();
    EXPECT_EQ(master.send_sync(t), sync_batch);
    EXPECT_EQ(master.last_batch_size(), sync_batch);
    for (std::size_t i = 0; i < co::kDriveCount; ++i) {
      const auto torque = static_cast<std::int16_t>(pick(3) == 0 ? 0 : static_cast<int>(pick(20001)) - 10000);
      master.drive(i).set_target_torque(torque);
      ref[i].frames(master.drive(i).target_torque_permille(), t, want);
    }
    EXPECT_EQ(master.send_commands(t), want.size() - sync_batch);
    EXPECT_EQ(master.last_batch_size(), want.size() - sync_batch);
    std::vector<CanFrame> got;
    while (auto f = port.take_tx()) got.push_back(*f);
    ASSERT_EQ(got.size(), want.size()) << "at t = " << t << " ns";
    for (std::size_t k = 0; k < got.size(); ++k) {
      ASSERT_EQ(got[k], want[k]) << "frame " << k << " at t = " << t << " ns, id 0x" << std::hex << want[k].id;
      if (want[k].id >= co::cob::kRpdo2 && want[k].id < co::cob::kRpdo2 + 0x80) ++rpdo2_compared;
    }
    frames_compared += got.size();
  }
};
}  // namespace

TEST(TransmitReference, RandomHistoriesGiveTheReferenceFrames) {
  std::uint64_t frames = 0;
  std::uint64_t rpdo2 = 0;
  for (std::uint32_t seed = 1; seed <= 40; ++seed) {
    History h(seed);
    for (int c = 0; c < 600; ++c) {
      h.step();
      if (::testing::Test::HasFatalFailure()) return;
    }
    frames += h.frames_compared;
    rpdo2 += h.rpdo2_compared;
  }
  // The histories send most RPDO2s from a steady state ending, not only from the walk.
  EXPECT_GT(frames, 40u * 600u * 3u);
  EXPECT_GT(rpdo2, 40u * 600u / 10u);
}

TEST(TransmitReference, SteadyRunningCycleStillResendsOnTheEventTimer) {
  History h(7);
  for (std::size_t i = 0; i < co::kDriveCount; ++i) {
    h.master.drive(i).enable();
    h.ref[i].sm.goal = cia402::Goal::kEnabled;
    ASSERT_TRUE(
        h.port.inject(pdo::encode(co::kDriveNodeIds[i], pdo::Status{statusword_of(cia402::State::kOperationEnabled)})));
    h.ref[i].state = cia402::State::kOperationEnabled;
  }
  // 1 ms steps only: the drives settle, then resend their controlword every 100 ms.
  std::uint64_t rpdo2 = 0;
  for (int c = 0; c < 1000; ++c) {
    const std::uint64_t t = h.clock.now_ns() + kMs;
    h.clock.set_ns(t);
    h.master.receive();
    std::vector<CanFrame> want;
    if (const auto s = h.ref_sync.poll(t)) want.push_back(*s);
    if (const auto hb = h.ref_hb.poll(co::NmtState::kOperational, t)) want.push_back(*hb);
    for (std::size_t i = 0; i < co::kDriveCount; ++i) h.ref[i].frames(0, t, want);
    h.master.send_sync(t);
    h.master.send_commands(t);
    std::vector<CanFrame> got;
    while (auto f = h.port.take_tx()) got.push_back(*f);
    ASSERT_EQ(got, want) << "cycle " << c;
    for (const auto& f : got) rpdo2 += f.id >= co::cob::kRpdo2 && f.id < co::cob::kRpdo2 + 0x80 ? 1 : 0;
  }
  // The first batch, then every 100 ms: 10 or 11 per drive in 1 s.
  EXPECT_GE(rpdo2, 3u * 10u);
  EXPECT_LE(rpdo2, 3u * 11u);
}

// CanopenJointDrive::cycle_frames alone, with room for 0, 1 or 2 frames: a due controlword
// that finds no room is not sent (and is chosen again), in a fault reset too.
TEST(TransmitReference, DriveCycleFramesWithLittleRoomGiveTheReferenceFrames) {
  std::mt19937 rng(11);
  auto pick = [&rng](std::uint32_t n) { return std::uniform_int_distribution<std::uint32_t>(0, n - 1)(rng); };
  std::uint64_t rpdo2 = 0;
  for (int run = 0; run < 40; ++run) {
    co::CanopenJointDrive d(co::kDriveNodeIds[0]);
    RefDrive ref{};
    ref.node = co::kDriveNodeIds[0];
    const flexarm::hal::monitor::SyncWindow window{};
    std::uint64_t t = 0;
    for (int c = 0; c < 400; ++c) {
      t += pick(4) == 0 ? pick(30) * kMs : kMs;
      switch (pick(12)) {
        case 0:
          d.enable();
          ref.sm.goal = cia402::Goal::kEnabled;
          break;
        case 1:
          d.fault_reset();
          ref.sm.request_fault_reset();
          break;
        case 2:
        case 3: {
          const auto st = pick(2) == 0 ? cia402::State::kFault : static_cast<cia402::State>(pick(8));
          const flexarm::hal::RxFrame rx{pdo::encode(ref.node, pdo::Status{statusword_of(st)}), t};
          ASSERT_TRUE(d.on_frame(rx, window));
          ref.state = st;
          break;
        }
        default: break;
      }
      const std::size_t room = pick(3);
      std::array<CanFrame, 2> out{};
      std::vector<CanFrame> want;
      ref.frames(d.target_torque_permille(), t, want, room);
      const std::size_t n = d.cycle_frames(std::span<CanFrame>(out.data(), room), t);
      ASSERT_EQ(n, want.size()) << "run " << run << " cycle " << c;
      for (std::size_t k = 0; k < n; ++k) ASSERT_EQ(out[k], want[k]) << "run " << run << " cycle " << c;
      rpdo2 += n == 2 ? 1 : 0;
    }
  }
  EXPECT_GT(rpdo2, 40u * 400u / 20u);
}
