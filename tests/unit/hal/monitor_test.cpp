// Detection times of heartbeat loss, RPDO deadline, SYNC window on the injected clock.
#include <gtest/gtest.h>

#include "flexarm/hal/clock.hpp"
#include "flexarm/hal/monitor.hpp"

namespace co = flexarm::hal::canopen;
namespace mon = flexarm::hal::monitor;
using flexarm::hal::ManualClock;

constexpr std::uint64_t kMs = 1'000'000;
constexpr std::uint64_t kUs = 1'000;

TEST(Deadline, ArmsOnFirstEventAndFiresOnce) {
  mon::Deadline d{};
  d.timeout_ns = 3 * kMs;              // 0x1400:05 = 3 ms
  EXPECT_FALSE(d.expired(100 * kMs));  // never armed
  d.feed(10 * kMs);
  EXPECT_FALSE(d.poll(13 * kMs));     // exactly at the deadline: not yet
  EXPECT_TRUE(d.poll(13 * kMs + 1));  // first ns after
  EXPECT_FALSE(d.poll(14 * kMs));     // reported once
  EXPECT_TRUE(d.expired(14 * kMs));
  d.feed(15 * kMs);
  EXPECT_FALSE(d.expired(16 * kMs));
  EXPECT_EQ(d.age_ns(16 * kMs), 1 * kMs);
}

TEST(HeartbeatConsumer, LossDetectedAfterConsumerTime) {
  ManualClock clock;
  mon::HeartbeatConsumer hb{2, co::kHeartbeatConsumer_ms * kMs};
  clock.set_ns(1 * kMs);
  EXPECT_FALSE(hb.lost(clock.now_ns()));
  hb.on_heartbeat({2, co::NmtState::kBootUp}, clock.now_ns());
  EXPECT_EQ(hb.boot_ups, 1u);
  EXPECT_FALSE(hb.operational(clock.now_ns()));
  // Producer at 100 ms: fine as long as heartbeats come.
  for (int i = 1; i <= 5; ++i) {
    clock.advance_ns(100 * kMs);
    hb.on_heartbeat({2, co::NmtState::kOperational}, clock.now_ns());
    EXPECT_TRUE(hb.operational(clock.now_ns()));
  }
  const std::uint64_t last = clock.now_ns();
  hb.on_heartbeat({3, co::NmtState::kOperational}, last + 200 * kMs);  // other node: ignored
  clock.set_ns(last + 250 * kMs);
  EXPECT_FALSE(hb.lost(clock.now_ns()));
  clock.advance_ns(1);
  EXPECT_TRUE(hb.lost(clock.now_ns()));  // detected 250 ms + 1 ns after the last one
  EXPECT_FALSE(hb.operational(clock.now_ns()));
}

TEST(SyncWindow, LatePdoDetection) {
  mon::SyncWindow w{};
  EXPECT_FALSE(w.in_window(0));  // no SYNC yet: everything is late
  w.on_sync(1, 10 * kMs);
  EXPECT_TRUE(w.in_window(10 * kMs + 150 * kUs));
  EXPECT_TRUE(w.in_window(10 * kMs + 900 * kUs));  // 0x1007 = 900 us: last on-time ns
  EXPECT_FALSE(w.in_window(10 * kMs + 900 * kUs + 1));
  EXPECT_FALSE(w.in_window(10 * kMs - 1));  // before the SYNC
  w.on_sync(2, 11 * kMs);
  EXPECT_EQ(w.missed_syncs, 0u);
  w.on_sync(4, 13 * kMs);  // counter 3 missing
  EXPECT_EQ(w.missed_syncs, 1u);
  w.on_sync(240, 14 * kMs);
  w.on_sync(1, 15 * kMs);  // wrap is not a gap... after a gap 4 -> 240 counted above
  EXPECT_EQ(w.missed_syncs, 2u);
}

TEST(HeartbeatProducer, BootUpThenPeriodic) {
  mon::HeartbeatProducer p{};
  p.node = 127;
  auto f = p.poll(co::NmtState::kOperational, 0);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->id, 0x77Fu);
  EXPECT_EQ(f->data[0], 0x00);  // boot-up
  EXPECT_FALSE(p.poll(co::NmtState::kOperational, 99 * kMs).has_value());
  f = p.poll(co::NmtState::kOperational, 100 * kMs);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->data[0], 0x05);
}

TEST(EventPdoTimer, InhibitAndEventTimer) {
  mon::EventPdoTimer t{};
  t.inhibit_ns = 10 * kMs;               // 0x1801:03 = 100 x 100 us
  t.event_ns = 100 * kMs;                // 0x1801:05
  EXPECT_TRUE(t.poll(false, 0));         // first transmission
  EXPECT_FALSE(t.poll(true, 5 * kMs));   // change inside the inhibit time: held
  EXPECT_TRUE(t.poll(false, 10 * kMs));  // sent when the inhibit time is over
  EXPECT_FALSE(t.poll(false, 50 * kMs));
  EXPECT_TRUE(t.poll(false, 110 * kMs));  // event timer refresh
}
