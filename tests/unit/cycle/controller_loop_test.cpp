// The controller loop's own parts (firmware/include/flexarm/fw/controller_loop.hpp): the
// fixed-size histogram that replaced the per-cycle latency vectors, the clock that reads
// the platform's wall clock once per cycle in real time, and the port that restamps
// received frames in lock-step. The loop as a whole runs in the sim tests (safe_state,
// period: flexarm-sim --transport canopen), the trace replays and the HIL tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "flexarm/fw/controller_loop.hpp"
#include "flexarm/hal/memory_can_port.hpp"
#include "flexarm/hal/trace_can_port.hpp"

using namespace flexarm;

namespace {

/// The nearest-rank percentile the vectors were reduced with before (flexarm-ctl).
std::uint64_t sorted_percentile(std::vector<std::uint64_t> v, double p) {
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::llround(p * static_cast<double>(v.size() - 1)));
  return v[std::min(i, v.size() - 1)];
}

struct CountingWall {
  std::uint64_t t = 0;
  mutable int reads = 0;
  [[nodiscard]] std::uint64_t wall_ns() const {
    ++reads;
    return t;
  }
  bool wait_readable(std::uint64_t /*timeout_ns*/) { return false; }
  void sleep_until(std::uint64_t abs_ns) { t = std::max(t, abs_ns); }
};
static_assert(fw::LoopPlatform<CountingWall>);

}  // namespace

TEST(LogHistogram, BucketsCoverEveryValueInOrder) {
  using H = fw::LogHistogram;
  for (std::uint64_t v = 0; v < H::kExact; ++v) EXPECT_EQ(H::lower(H::index(v)), v);
  for (std::size_t i = 1; i < H::kBins; ++i) {
    ASSERT_LT(H::lower(i - 1), H::lower(i)) << i;
    EXPECT_EQ(H::index(H::lower(i)), i) << i;          // the lower end is in its own bucket
    EXPECT_EQ(H::index(H::lower(i) - 1), i - 1) << i;  // and the value below it in the one before
  }
  EXPECT_EQ(H::index(~std::uint64_t{0}), H::kBins - 1);
}

TEST(LogHistogram, PercentilesWithinOneBucketOfTheSortedValues) {
  std::mt19937_64 rng(7);
  std::lognormal_distribution<double> dist(11.0, 1.0);  // ~60 us, a long tail
  std::vector<std::uint64_t> v;
  fw::LogHistogram h;
  for (int i = 0; i < 5000; ++i) {
    const auto x = static_cast<std::uint64_t>(dist(rng));
    v.push_back(x);
    h.add(x);
  }
  EXPECT_EQ(h.count(), v.size());
  EXPECT_EQ(h.max(), *std::max_element(v.begin(), v.end()));
  double sum = 0;
  for (auto x : v) sum += static_cast<double>(x);
  EXPECT_NEAR(h.mean(), sum / static_cast<double>(v.size()), 1e-6 * h.mean());
  for (const double p : {0.0, 0.5, 0.9, 0.99, 0.999, 1.0}) {
    const std::uint64_t exact = sorted_percentile(v, p);
    const std::uint64_t got = h.percentile(p);
    EXPECT_LE(got, exact) << p;
    EXPECT_EQ(fw::LogHistogram::index(got), fw::LogHistogram::index(exact)) << p;
  }
}

TEST(LogHistogram, SmallCountsAreExact) {
  // System calls per cycle: small integers, so the percentiles equal the sorted ones.
  std::vector<std::uint64_t> v{3, 5, 5, 7, 4, 12, 3, 5, 63, 5};
  fw::LogHistogram h;
  for (auto x : v) h.add(x);
  for (const double p : {0.5, 0.99}) EXPECT_EQ(h.percentile(p), sorted_percentile(v, p)) << p;
  EXPECT_EQ(fw::LogHistogram{}.percentile(0.5), 0U);
}

TEST(LoopClock, LockStepIsSetByTheLoop) {
  fw::LoopClock c;
  EXPECT_FALSE(c.real_time());
  c.set_ns(5000);
  c.advance_ns(10);
  EXPECT_EQ(c.now_ns(), 5010U);
}

TEST(LoopClock, RealTimeReadsTheWallClockOncePerRefresh) {
  CountingWall w;
  w.t = 100;
  fw::LoopClock c;
  c.use_wall_clock(w);
  EXPECT_TRUE(c.real_time());
  EXPECT_EQ(c.now_ns(), 100U);
  w.t = 900;
  EXPECT_EQ(c.now_ns(), 100U);  // no read until refresh()
  c.at_least(400);              // a receive stamp or the slot: a lower bound
  EXPECT_EQ(c.now_ns(), 400U);
  EXPECT_EQ(w.reads, 1);
  c.refresh();
  EXPECT_EQ(c.now_ns(), 900U);
  EXPECT_EQ(w.reads, 2);
}

TEST(LoopPort, LockStepRestampsRealTimeKeepsTheNewestStamp) {
  hal::ManualClock unused;
  hal::MemoryCanPort<16> inner(unused);
  fw::LoopClock c;
  fw::LoopPort port(inner, c);
  hal::CanFrame f{};
  f.id = 0x181;
  f.len = 8;
  std::array<hal::RxFrame, 4> rx{};

  c.set_ns(7000);
  inner.inject_at(f, 123);
  ASSERT_EQ(port.receive(rx), 1U);
  EXPECT_EQ(rx[0].t_ns, 7000U);  // the simulated time
  EXPECT_EQ(port.newest_rx_ns(), 0U);

  CountingWall w;
  w.t = 10'000;
  c.use_wall_clock(w);
  EXPECT_EQ(c.now_ns(), 10'000U);
  inner.inject_at(f, 12'000);
  inner.inject_at(f, 11'000);
  ASSERT_EQ(port.receive(rx), 2U);
  EXPECT_EQ(rx[0].t_ns, 12'000U);  // the kernel's stamps are kept
  EXPECT_EQ(port.newest_rx_ns(), 12'000U);
  EXPECT_EQ(c.now_ns(), 12'000U);  // and advance the clock
  w.t = 20'000;
  hal::CanFrame cmd{};
  cmd.id = hal::canopen::cob::kRpdo1 + 1;
  cmd.len = 8;
  ASSERT_EQ(port.send(std::span<const hal::CanFrame>(&cmd, 1)), 1U);
  EXPECT_EQ(c.now_ns(), 20'000U);  // a command batch refreshes the clock
}

TEST(LoopPort, LossCountersAreTheInnerPortsCounters) {
  hal::ManualClock unused;
  hal::MemoryCanPort<2> inner(unused);  // the default CanPort::loss_counters (from counters())
  fw::LoopClock c;
  fw::LoopPort port(inner, c);
  hal::CanFrame f{};
  f.id = 0x181;
  for (int i = 0; i < 5; ++i) inner.inject_at(f, 0);  // 3 lost: the ring holds 2
  inner.set_bus_state(hal::CanBusState::kInterfaceDown);
  inner.set_bus_state(hal::CanBusState::kErrorActive);
  inner.set_bus_state(hal::CanBusState::kInterfaceDown);
  const hal::CanPortCounters all = inner.counters();
  ASSERT_EQ(all.rx_overflow, 3U);
  ASSERT_EQ(all.link_down_events, 2U);
  for (const hal::CanLossCounters lc : {inner.loss_counters(), port.loss_counters()}) {
    EXPECT_EQ(lc.rx_overflow, all.rx_overflow);
    EXPECT_EQ(lc.link_down_events, all.link_down_events);
  }
}

namespace {
struct NullSink final : hal::TxSink {
  void transmitted(const hal::CanFrame& /*f*/) override {}
};

/// The trace port's documented delivery (trace_can_port.hpp), one frame at a time: a
/// group is due once the controller's (SYNCs, frames since) reached its key; a group
/// flagged kAfterWait only after a wait with nothing delivered since.
struct TraceModel {
  const std::vector<hal::TraceGroup>& groups;
  const std::vector<hal::TraceFrame>& frames;
  std::size_t group = 0, in_group = 0, frame = 0;
  std::uint32_t syncs = 0, tx = 0;
  bool waited = false;

  [[nodiscard]] bool due() const {
    if (group >= groups.size() || frame >= frames.size()) return false;
    const hal::TraceGroup& g = groups[group];
    const bool reached = g.sync < syncs || (g.sync == syncs && g.tx <= tx);
    const bool after_wait = in_group == 0 && (g.flags & hal::TraceGroup::kAfterWait) != 0;
    return reached && (!after_wait || waited);
  }
  std::vector<hal::TraceFrame> receive(std::size_t len) {
    std::vector<hal::TraceFrame> got;
    while (got.size() < len && due()) {
      got.push_back(frames[frame++]);
      waited = false;
      if (++in_group == groups[group].count) {
        ++group;
        in_group = 0;
      }
    }
    return got;
  }
  void sent(const hal::CanFrame& f) {
    if (hal::is_sync_frame(f)) {
      ++syncs;
      tx = 1;
    } else {
      ++tx;
    }
  }
};
}  // namespace

// LoopPort over the trace port stamps each frame as the port writes it (receive_stamped,
// one pass): the same frames, stamps and counters as the general path (the port's receive()
// through hal::CanPort, then the restamp loop), and the frames of the port's documented
// delivery (TraceModel), on random traces, reads and sends.
TEST(LoopPort, StampingTracePortIsTheRestampedReceive) {
  std::mt19937 rng(12345);
  for (int trace = 0; trace < 50; ++trace) {
    std::vector<hal::TraceGroup> groups;
    std::vector<hal::TraceFrame> frames;
    std::uint32_t sync = 0;
    for (int g = 0; g < 60; ++g) {
      sync += static_cast<std::uint32_t>(rng() % 2);
      hal::TraceGroup tg{};
      tg.sync = sync;
      tg.tx = static_cast<std::uint16_t>(1 + rng() % 3);
      tg.count = static_cast<std::uint8_t>(1 + rng() % 20);
      tg.flags = rng() % 5 == 0 ? hal::TraceGroup::kAfterWait : 0;
      groups.push_back(tg);
      for (int k = 0; k < tg.count; ++k) {
        hal::TraceFrame f{};
        f.id = static_cast<std::uint16_t>(rng() % 0x800);
        f.len = static_cast<std::uint8_t>(rng() % 9);
        for (std::size_t b = 0; b < f.len; ++b) f.data[b] = static_cast<std::uint8_t>(rng());
        frames.push_back(f);
      }
    }
    NullSink sink_a;
    NullSink sink_b;
    hal::TraceCanPort a(groups, frames, sink_a);
    hal::TraceCanPort b(groups, frames, sink_b);
    fw::LoopClock ca;
    fw::LoopClock cb;
    fw::LoopPort<hal::TraceCanPort> fast(a, ca);  // receive_stamped
    fw::LoopPort<hal::CanPort> general(b, cb);    // receive() + the restamp loop
    TraceModel model{groups, frames};
    std::array<hal::RxFrame, 16> ra{};
    std::array<hal::RxFrame, 16> rb{};
    std::uint64_t t = 0;
    std::size_t got = 0;
    while (!a.exhausted() && t < 100'000'000) {
      t += 1 + rng() % 1'000'000;
      ca.set_ns(t);
      cb.set_ns(t);
      const std::size_t len = 1 + rng() % 16;
      // Poisoned buffers: every stamp and byte the fast path writes is checked.
      for (auto* buf : {&ra, &rb}) {
        for (auto& r : *buf) {
          r.t_ns = 0xDEADBEEF;
          r.frame.id = 0xFFFF;
        }
      }
      const std::size_t na = fast.receive(std::span<hal::RxFrame>(ra.data(), len));
      const std::size_t nb = general.receive(std::span<hal::RxFrame>(rb.data(), len));
      ASSERT_EQ(na, nb);
      const std::vector<hal::TraceFrame> want = model.receive(len);
      ASSERT_EQ(na, want.size());
      got += na;
      for (std::size_t i = 0; i < na; ++i) {
        EXPECT_EQ(ra[i].t_ns, t);
        EXPECT_EQ(ra[i].t_ns, rb[i].t_ns);
        EXPECT_EQ(ra[i].frame.id, rb[i].frame.id);
        EXPECT_EQ(ra[i].frame.id, want[i].id);
        EXPECT_EQ(ra[i].frame.len, want[i].len);
        EXPECT_EQ(ra[i].frame.len, rb[i].frame.len);
        EXPECT_EQ(ra[i].frame.fd, rb[i].frame.fd);
        EXPECT_EQ(ra[i].frame.rtr, rb[i].frame.rtr);
        for (std::size_t k = 0; k < hal::CanFrame::kMaxClassicalLen; ++k)
          EXPECT_EQ(ra[i].frame.data[k], rb[i].frame.data[k]);
        for (std::size_t k = 0; k < hal::CanFrame::kMaxClassicalLen; ++k)
          EXPECT_EQ(ra[i].frame.data[k], want[i].data[k]);
      }
      if (na < ra.size()) {
        EXPECT_EQ(ra[na].t_ns, 0xDEADBEEFU);  // nothing past the frames received
      }
      EXPECT_EQ(a.counters().rx_frames, b.counters().rx_frames);
      EXPECT_EQ(a.counters().rx_frames, model.frame);
      EXPECT_EQ(a.groups_delivered(), model.group);
      EXPECT_EQ(a.ready(), model.due());
      // The controller's side: a SYNC or another frame now and then, a wait.
      const std::uint32_t act = static_cast<std::uint32_t>(rng() % 4);
      hal::CanFrame s{};
      s.id = act == 0 ? 0x080 : 0x201;
      if (act < 2) {
        fast.send(std::span<const hal::CanFrame>(&s, 1));
        general.send(std::span<const hal::CanFrame>(&s, 1));
        model.sent(s);
      } else if (act == 2) {
        a.note_wait();
        b.note_wait();
        model.waited = true;
      }
      if (::testing::Test::HasFailure()) return;
    }
    EXPECT_EQ(a.groups_delivered(), b.groups_delivered());
    EXPECT_GT(got, 0U);
  }
}
