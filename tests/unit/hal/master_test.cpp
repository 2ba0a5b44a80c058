// The controller side over an in-memory port on a manual clock: cycle frames (the SYNC
// batch, then the command batch), feedback
// freshness, late PDOs, heartbeat loss, enable sequence, malformed frames counted.
#include <gtest/gtest.h>

#include <vector>

#include "flexarm/hal/canopen_master.hpp"
#include "flexarm/hal/memory_can_port.hpp"

namespace co = flexarm::hal::canopen;
namespace pdo = flexarm::hal::pdo;
namespace cia402 = flexarm::hal::cia402;
using flexarm::hal::CanFrame;
using flexarm::hal::ManualClock;
using flexarm::hal::MemoryCanPort;

namespace {
constexpr std::uint64_t kMs = 1'000'000;
constexpr std::uint64_t kUs = 1'000;

struct Bus : ::testing::Test {
  ManualClock clock;
  MemoryCanPort<256> port{clock};
  co::Master master{port};

  std::vector<CanFrame> drain() {
    std::vector<CanFrame> v;
    while (auto f = port.take_tx()) v.push_back(*f);
    return v;
  }
  void heartbeat_all(co::NmtState s) {
    for (int n = 1; n <= 4; ++n) port.inject(co::encode_heartbeat({static_cast<co::NodeId>(n), s}));
  }
  void status(co::NodeId n, std::uint16_t sw) { port.inject(pdo::encode(n, pdo::Status{sw})); }
  /// The cycle's two batches at one time: SYNC (+ heartbeat), then the drives' commands.
  void cycle_batches() {
    master.send_sync(clock.now_ns());
    master.send_commands(clock.now_ns());
  }
};
}  // namespace

TEST_F(Bus, CycleFramesAndOrder) {
  clock.set_ns(1 * kMs);
  master.drive(0).set_target_torque(2500);  // 0.025 Nm
  cycle_batches();
  const auto f = drain();
  // SYNC, master boot-up, then per drive RPDO1 + first RPDO2.
  ASSERT_EQ(f.size(), 2u + 3u * 2u);
  EXPECT_EQ(f[0].id, 0x080u);
  EXPECT_EQ(f[0].len, 1);
  EXPECT_EQ(f[0].data[0], 1);
  EXPECT_EQ(f[1].id, 0x77Fu);
  EXPECT_EQ(f[2].id, 0x201u);
  EXPECT_EQ(f[2].data[0], 0xC4);  // 2500 = 0x09C4
  EXPECT_EQ(f[2].data[1], 0x09);
  EXPECT_EQ(f[3].id, 0x301u);
  clock.advance_ns(1 * kMs);
  cycle_batches();
  const auto g = drain();
  ASSERT_EQ(g.size(), 4u);  // SYNC + 3 torque commands; controlwords unchanged
  EXPECT_EQ(g[0].data[0], 2);
}

TEST_F(Bus, FeedbackFreshnessAndLatePdo) {
  clock.set_ns(10 * kMs);
  cycle_batches();  // SYNC at 10 ms
  drain();
  heartbeat_all(co::NmtState::kOperational);
  status(1, 0x0237);  // operation enabled
  clock.advance_ns(200 * kUs);
  port.inject(pdo::encode(1, pdo::Feedback{262144, 0, 100}));  // a quarter of 2^20 counts
  port.inject(pdo::encode(4, pdo::Deflection{2000}));
  master.receive();
  auto s = master.drive(0).evaluate(clock.now_ns());
  EXPECT_TRUE(s.usable);
  // The raw bus integers, unconverted (the firmware converts them: fw/raw_units.hpp).
  EXPECT_EQ(s.position_counts, 262144);
  EXPECT_EQ(s.torque_permille, 100);  // 100 per mille of 10 mNm
  EXPECT_EQ(s.state, cia402::State::kOperationEnabled);
  EXPECT_EQ(s.feedback_t_ns, 10 * kMs + 200 * kUs);
  EXPECT_EQ(master.gauge().evaluate(clock.now_ns()).deflection_lsb, 2000);  // 2 um
  EXPECT_TRUE(master.gauge().evaluate(clock.now_ns()).usable);
  // Late: arrives 950 us after the SYNC -> discarded and counted.
  port.inject_at(pdo::encode(1, pdo::Feedback{0, 0, 0}), 10 * kMs + 950 * kUs);
  master.receive();
  EXPECT_EQ(master.drive(0).stats().late, 1u);
  EXPECT_EQ(master.drive(0).evaluate(clock.now_ns()).position_counts, 262144);
  // No feedback for 3 ms + 1 ns: not usable any more.
  EXPECT_TRUE(master.drive(0).evaluate(10 * kMs + 3200 * kUs).usable);
  EXPECT_FALSE(master.drive(0).evaluate(10 * kMs + 3200 * kUs + 1).usable);
}

TEST_F(Bus, HeartbeatLossAndPreOperational) {
  clock.set_ns(1 * kMs);
  cycle_batches();
  heartbeat_all(co::NmtState::kOperational);
  status(2, 0x0237);
  port.inject(pdo::encode(2, pdo::Feedback{}));
  master.receive();
  EXPECT_TRUE(master.drive(1).evaluate(clock.now_ns()).usable);
  // Node leaves operational silently (its heartbeat says pre-operational): not usable.
  port.inject(co::encode_heartbeat({2, co::NmtState::kPreOperational}));
  master.receive();
  EXPECT_FALSE(master.drive(1).evaluate(clock.now_ns()).usable);
  EXPECT_TRUE(master.drive(1).heartbeat().deadline.armed);
  EXPECT_TRUE(master.drive(1).heartbeat().lost(clock.now_ns() + 250 * kMs + 1));
}

TEST_F(Bus, EnableSequenceAndFaultReset) {
  clock.set_ns(1 * kMs);
  auto& d = master.drive(2);
  auto last_cw = [&]() -> int {
    int cw = -1;
    for (const auto& f : drain()) {
      if (f.id == 0x303) cw = f.data[0] | (f.data[1] << 8);
    }
    return cw;
  };
  status(3, 0x0250);  // switch on disabled
  master.receive();
  d.enable();
  cycle_batches();
  EXPECT_EQ(last_cw(), 0x06);
  status(3, 0x0231);  // ready to switch on
  master.receive();
  clock.advance_ns(kMs);
  cycle_batches();
  EXPECT_EQ(last_cw(), 0x07);
  status(3, 0x0233);
  master.receive();
  clock.advance_ns(kMs);
  cycle_batches();
  EXPECT_EQ(last_cw(), 0x0F);
  // Fault: the master holds 0x00 until asked, then one 0x80 edge.
  status(3, 0x0218);
  master.receive();
  clock.advance_ns(kMs);
  cycle_batches();
  EXPECT_EQ(last_cw(), 0x00);
  d.fault_reset();
  clock.advance_ns(kMs);
  cycle_batches();
  EXPECT_EQ(last_cw(), 0x80);
  clock.advance_ns(kMs);
  cycle_batches();
  EXPECT_EQ(last_cw(), 0x00);
  // EMCY is recorded.
  port.inject(co::encode_emcy({3, 0x8250, 0x11, {}}));
  master.receive();
  EXPECT_EQ(d.emcy_count(), 1u);
  EXPECT_EQ(d.last_emcy().error_code, 0x8250);
}

TEST_F(Bus, MalformedFramesCountedNeverApplied) {
  clock.set_ns(1 * kMs);
  cycle_batches();
  CanFrame short_fb = pdo::encode(1, pdo::Feedback{1000, 0, 0});
  short_fb.len = 6;
  port.inject(short_fb);
  CanFrame rtr = pdo::encode(1, pdo::Feedback{});
  rtr.rtr = true;
  port.inject(rtr);
  CanFrame bad = pdo::encode(1, pdo::Feedback{});
  bad.data[6] = 0x00;
  bad.data[7] = 0x80;  // torque -32768: reserved
  port.inject(bad);
  CanFrame unknown{};
  unknown.id = 0x7E5;
  port.inject(unknown);
  CanFrame rpdo3{};
  rpdo3.id = 0x381;  // TPDO3 of drive 1: not in the mapping
  port.inject(rpdo3);
  master.receive();
  const auto& st = master.drive(0).stats();
  EXPECT_EQ(st.wrong_len, 1u);
  EXPECT_EQ(st.rtr, 1u);
  EXPECT_EQ(st.out_of_range, 1u);
  EXPECT_EQ(st.wrong_id, 1u);
  EXPECT_EQ(master.unknown().wrong_id, 1u);
  EXPECT_FALSE(master.drive(0).evaluate(clock.now_ns()).has_feedback);
}

TEST(MemoryCanPort, RingCapacityAndCounters) {
  ManualClock clock;
  MemoryCanPort<4> port{clock};
  CanFrame f{};
  CanFrame five[5]{};
  EXPECT_EQ(port.send(five), 4u);
  EXPECT_EQ(port.counters().tx_dropped, 1u);
  EXPECT_EQ(port.tx_pending(), 4u);
  port.set_bus_state(flexarm::hal::CanBusState::kBusOff);
  EXPECT_EQ(port.send({&f, 1}), 0u);
  clock.set_ns(42);
  port.inject(f);
  flexarm::hal::RxFrame out[2]{};
  EXPECT_EQ(port.receive(out), 1u);
  EXPECT_EQ(out[0].t_ns, 42u);
}

TEST_F(Bus, ReservedTorqueValueIsRefusedAndSentAsTheRangeEnd) {
  clock.set_ns(1 * kMs);
  EXPECT_TRUE(master.drive(0).set_target_torque(-32767));
  EXPECT_EQ(master.drive(0).target_torque_permille(), -32767);
  EXPECT_FALSE(master.drive(0).set_target_torque(-32768));  // units::kInt16Invalid
  EXPECT_EQ(master.drive(0).target_torque_permille(), -32767);
  EXPECT_TRUE(master.drive(0).set_target_torque(32767));
  EXPECT_EQ(master.drive(0).target_torque_permille(), 32767);
}

TEST_F(Bus, SyncAndCommandsAreSeparateBatches) {
  clock.set_ns(5 * kMs);
  master.drive(1).set_target_torque(-100);   // -0.001 Nm
  EXPECT_EQ(master.send_sync(5 * kMs), 2u);  // SYNC + master boot-up
  EXPECT_TRUE(master.sync_sent());
  auto a = drain();
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].id, 0x080u);
  EXPECT_EQ(a[1].id, 0x77Fu);
  EXPECT_EQ(master.sync_window().last_sync_ns, 5 * kMs);
  // Not due again within the period.
  EXPECT_EQ(master.send_sync(5 * kMs + 999 * kUs), 0u);
  EXPECT_FALSE(master.sync_sent());
  EXPECT_EQ(master.send_commands(5 * kMs + 300 * kUs), 6u);  // 3 x (RPDO1 + first RPDO2)
  auto b = drain();
  ASSERT_EQ(b.size(), 6u);
  EXPECT_EQ(b[0].id, 0x201u);
  EXPECT_EQ(b[2].id, 0x202u);
  EXPECT_EQ(b[2].data[0], 0x9C);  // -100 = 0xFF9C
  EXPECT_EQ(b[4].id, 0x203u);
  EXPECT_EQ(master.send_sync(6 * kMs), 1u);
  EXPECT_EQ(drain()[0].data[0], 2);
}

TEST_F(Bus, SdoClientThroughMaster) {
  clock.set_ns(1 * kMs);
  ASSERT_TRUE(master.sdo_download(2, 0x6060, 0, 10, 1, clock.now_ns()));
  const auto req = drain();
  ASSERT_EQ(req.size(), 1u);
  EXPECT_EQ(req[0].id, 0x602u);
  EXPECT_EQ(req[0].data[0], 0x2F);
  CanFrame ok{};
  ok.id = 0x582;
  ok.len = 8;
  ok.data = {0x60, 0x60, 0x60, 0x00};
  port.inject(ok);
  master.receive();
  EXPECT_EQ(master.sdo_result().status, flexarm::hal::sdo::Client::Status::kDone);
  EXPECT_EQ(master.unknown().wrong_id, 0u);
  // Timeout on the injected clock: abort 0x05040000 sent once.
  ASSERT_TRUE(master.sdo_upload(3, 0x6072, 0, clock.now_ns()));
  drain();
  master.sdo_poll(clock.now_ns() + 50 * kMs);
  const auto ab = drain();
  ASSERT_EQ(ab.size(), 1u);
  EXPECT_EQ(ab[0].data[0], 0x80);
  EXPECT_EQ(master.sdo_result().abort_code, 0x05040000u);
  // SDO answers outside a transfer are counted as unknown.
  port.inject(ok);
  master.receive();
  EXPECT_EQ(master.unknown().wrong_id, 1u);
}
