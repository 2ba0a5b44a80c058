// Master::receive's fast path (branch q9rx: one route table access per frame, the nodes'
// TPDO1s decoded in place by CanopenJointDrive::on_feedback / CanopenStrainGauge::
// on_deflection) against the general path it replaced (classify, the node table and the
// devices' on_frame for every frame, the former Master::receive loop, kept below as the
// reference), on random histories of SYNCs and frames: every device state, counter and
// monitor the same after every burst.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "flexarm/hal/canopen_master.hpp"
#include "flexarm/hal/memory_can_port.hpp"

namespace co = flexarm::hal::canopen;
using flexarm::hal::CanFrame;
using flexarm::hal::ManualClock;
using flexarm::hal::MemoryCanPort;
using flexarm::hal::RxFrame;

namespace {
struct Lcg {  // deterministic, no <random> state to seed
  std::uint64_t s = 0x2545F4914F6CDD1Dull;
  std::uint32_t next() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<std::uint32_t>(s >> 33);
  }
  bool one_in(std::uint32_t n) { return next() % n == 0; }
};

/// The former Master::receive dispatch, on devices of its own: classify, the node slot,
/// the device's general on_frame (no SDO transfer runs in these histories).
struct Reference {
  std::array<co::CanopenJointDrive, co::kDriveCount> drives{co::CanopenJointDrive{co::kDriveNodeIds[0]},
                                                            co::CanopenJointDrive{co::kDriveNodeIds[1]},
                                                            co::CanopenJointDrive{co::kDriveNodeIds[2]}};
  co::CanopenStrainGauge gauge{};
  co::RxStats unknown{};
  std::uint64_t node_frames = 0, foreign_syncs = 0, foreign_nmt = 0;
  co::NodeId foreign_nmt_node = 0;

  void offer(const RxFrame& rx, const flexarm::hal::monitor::SyncWindow& window) {
    const co::CobInfo info = co::classify(rx.frame.id);
    if (info.kind == co::CobKind::kSync) {
      ++foreign_syncs;
      return;
    }
    if (info.kind == co::CobKind::kNmt) {
      ++foreign_nmt;
      co::NmtMessage m{};
      foreign_nmt_node = co::decode_nmt(rx.frame, m) == co::DecodeStatus::kOk ? m.node : 0;
      return;
    }
    bool claimed = false;
    if (const std::uint8_t slot = co::kNodeSlot[info.node & 0x7Fu]; slot != 0) {
      const co::NodeDef& nd = co::kNodes[slot - 1];
      claimed = nd.role == co::NodeRole::kDrive ? drives[nd.index].on_frame(rx, info, window)
                                                : gauge.on_frame(rx, info, window);
    }
    if (claimed)
      ++node_frames;
    else
      co::count(unknown, co::DecodeStatus::kWrongId);
  }
};
static_assert(co::kDriveCount == 3, "Reference::drives lists three drives");

CanFrame random_frame(Lcg& r) {
  CanFrame f{};
  // Mostly the nodes' TPDO1s (the fast path, nodes 1..4 and a node outside the table),
  // then the other objects of the nodes, sometimes any id (also above 11 bits).
  static constexpr std::uint32_t kBases[] = {0x000, 0x080, 0x280, 0x580, 0x700, 0x200, 0x600};
  const std::uint32_t pick = r.next() % 8;
  if (pick < 4) {
    f.id = 0x180 + 1 + r.next() % 5;
  } else if (pick < 7) {
    f.id = kBases[r.next() % 7] + r.next() % 6;
  } else {
    f.id = r.next() % 0x1000;
  }
  const bool gauge = f.id == 0x184;
  f.len = static_cast<std::uint8_t>(gauge ? 4 : 8);
  if (f.id >= 0x700) f.len = 1;
  if (f.id >= 0x280 && f.id < 0x300) f.len = 2;
  if (r.one_in(8)) f.len = static_cast<std::uint8_t>(r.next() % 9);
  f.rtr = r.one_in(16);
  for (std::size_t k = 0; k < 8; ++k) f.data[k] = static_cast<std::uint8_t>(r.next());
  if (f.id >= 0x700) {
    static constexpr std::uint8_t kStates[] = {0x00, 0x04, 0x05, 0x7F, 0x05, 0x03};
    f.data[0] = kStates[r.next() % 6];
  }
  // The reserved invalid values (units.hpp): INT16 -32768 in velocity or torque, the
  // gauge's INT32 sensor-fault value.
  if (r.one_in(10)) {
    f.data[4] = 0x00;
    f.data[5] = 0x80;
  }
  if (r.one_in(10)) {
    f.data[6] = 0x00;
    f.data[7] = 0x80;
  }
  if (gauge && r.one_in(6)) {
    f.data[0] = f.data[1] = f.data[2] = 0x00;
    f.data[3] = 0x80;
  }
  return f;
}

void expect_same_stats(const co::RxStats& a, const co::RxStats& b) {
  EXPECT_EQ(a.accepted, b.accepted);
  EXPECT_EQ(a.wrong_id, b.wrong_id);
  EXPECT_EQ(a.wrong_len, b.wrong_len);
  EXPECT_EQ(a.rtr, b.rtr);
  EXPECT_EQ(a.out_of_range, b.out_of_range);
  EXPECT_EQ(a.late, b.late);
}
void expect_same_heartbeat(const flexarm::hal::monitor::HeartbeatConsumer& a,
                           const flexarm::hal::monitor::HeartbeatConsumer& b) {
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.seen, b.seen);
  EXPECT_EQ(a.boot_ups, b.boot_ups);
  EXPECT_EQ(a.count, b.count);
  EXPECT_EQ(a.deadline.last_ns, b.deadline.last_ns);
  EXPECT_EQ(a.deadline.armed, b.deadline.armed);
}
void expect_same_drive(const co::CanopenJointDrive& a, const co::CanopenJointDrive& b, std::uint64_t now_ns) {
  const auto& x = a.latest();
  const auto& y = b.latest();
  EXPECT_EQ(x.position_counts, y.position_counts);
  EXPECT_EQ(x.velocity_lsb, y.velocity_lsb);
  EXPECT_EQ(x.torque_permille, y.torque_permille);
  EXPECT_EQ(x.statusword, y.statusword);
  EXPECT_EQ(x.state, y.state);
  EXPECT_EQ(x.feedback_t_ns, y.feedback_t_ns);
  EXPECT_EQ(x.status_t_ns, y.status_t_ns);
  EXPECT_EQ(x.has_feedback, y.has_feedback);
  // usable reads the feedback deadline and the heartbeat: at now and later.
  for (const std::uint64_t dt : {0ull, 2'000'000ull, 4'000'000ull, 300'000'000ull})
    EXPECT_EQ(a.evaluate(now_ns + dt).usable, b.evaluate(now_ns + dt).usable);
  EXPECT_EQ(a.feedback_count(), b.feedback_count());
  EXPECT_EQ(a.emcy_count(), b.emcy_count());
  EXPECT_EQ(a.last_emcy(), b.last_emcy());
  expect_same_stats(a.stats(), b.stats());
  expect_same_heartbeat(a.heartbeat(), b.heartbeat());
}
void expect_same_gauge(const co::CanopenStrainGauge& a, const co::CanopenStrainGauge& b, std::uint64_t now_ns) {
  const auto& x = a.latest();
  const auto& y = b.latest();
  EXPECT_EQ(x.deflection_lsb, y.deflection_lsb);
  EXPECT_EQ(x.t_ns, y.t_ns);
  EXPECT_EQ(x.has_sample, y.has_sample);
  EXPECT_EQ(x.sensor_fault, y.sensor_fault);
  for (const std::uint64_t dt : {0ull, 2'000'000ull, 4'000'000ull, 300'000'000ull})
    EXPECT_EQ(a.evaluate(now_ns + dt).usable, b.evaluate(now_ns + dt).usable);
  EXPECT_EQ(a.sample_count(), b.sample_count());
  EXPECT_EQ(a.sensor_faults(), b.sensor_faults());
  EXPECT_EQ(a.emcy_count(), b.emcy_count());
  EXPECT_EQ(a.last_emcy(), b.last_emcy());
  expect_same_stats(a.stats(), b.stats());
  expect_same_heartbeat(a.heartbeat(), b.heartbeat());
}
}  // namespace

TEST(MasterReceive, RouteOfEveryIdIsClassifyAndTheNodeSlot) {
  for (std::uint32_t id = 0; id < 0x1000; ++id) {
    const co::CobInfo info = co::classify(id);
    const co::Route r = co::route(id);
    ASSERT_EQ(r.kind, info.kind) << id;
    ASSERT_EQ(r.slot, info.node != 0 ? co::kNodeSlot[info.node] : 0) << id;
  }
}

TEST(MasterReceive, FastPathIsTheGeneralPathOnRandomFrames) {
  Lcg r;
  for (int history = 0; history < 40; ++history) {
    ManualClock clock;
    MemoryCanPort<256> port{clock};
    co::Master master{port};
    Reference ref;
    std::uint64_t t = 1'000'000;
    for (int burst = 0; burst < 200; ++burst) {
      // SYNCs on the grid, sometimes one skipped or late (the window's own history).
      t += r.one_in(10) ? 2'000'000 + r.next() % 500'000 : 1'000'000;
      if (!r.one_in(12)) master.send_sync(t);
      const std::size_t frames = r.next() % 24;  // > 16 sometimes: a second port read
      for (std::size_t k = 0; k < frames; ++k) {
        // Stamps around the SYNC: inside the 0x1007 window, before it, after it.
        const std::uint32_t where = r.next() % 8;
        const std::uint64_t ts = where == 0   ? t - 1 - r.next() % 1000
                                 : where == 1 ? t + 900'000 + r.next() % 200'000
                                              : t + r.next() % 900'001;
        ASSERT_TRUE(port.inject_at(random_frame(r), ts));
      }
      // The reference sees the same frames in the same order, with the window as it was.
      std::array<RxFrame, 32> copy{};
      const std::size_t n = port.receive(copy);
      for (std::size_t k = 0; k < n; ++k) port.inject_at(copy[k].frame, copy[k].t_ns);
      EXPECT_EQ(master.receive(), n);
      for (std::size_t k = 0; k < n; ++k) ref.offer(copy[k], master.sync_window());
      for (std::size_t i = 0; i < co::kDriveCount; ++i) expect_same_drive(master.drive(i), ref.drives[i], t);
      expect_same_gauge(master.gauge(), ref.gauge, t);
      expect_same_stats(master.unknown(), ref.unknown);
      EXPECT_EQ(master.node_frames(), ref.node_frames);
      EXPECT_EQ(master.foreign_syncs(), ref.foreign_syncs);
      EXPECT_EQ(master.foreign_nmt(), ref.foreign_nmt);
      EXPECT_EQ(master.foreign_nmt_node(), ref.foreign_nmt_node);
      if (::testing::Test::HasFailure()) return;
    }
  }
}

TEST(MasterReceive, RandomHistoriesReachEveryOutcomeOfTheFastPath) {
  // The histories above are not vacuous: each TPDO1 outcome happens on both devices.
  Lcg r;
  ManualClock clock;
  MemoryCanPort<256> port{clock};
  co::Master master{port};
  std::uint64_t t = 1'000'000;
  for (int burst = 0; burst < 400; ++burst) {
    t += 1'000'000;
    master.send_sync(t);
    for (int k = 0; k < 12; ++k) {
      const std::uint32_t where = r.next() % 8;
      const std::uint64_t ts = where == 0 ? t - 1 : where == 1 ? t + 950'000 : t + r.next() % 900'001;
      ASSERT_TRUE(port.inject_at(random_frame(r), ts));
    }
    master.receive();
  }
  for (const auto* s : {&master.drive(0).stats(), &master.gauge().stats()}) {
    EXPECT_GT(s->accepted, 0u);
    EXPECT_GT(s->wrong_len, 0u);
    EXPECT_GT(s->rtr, 0u);
    EXPECT_GT(s->out_of_range, 0u);
    EXPECT_GT(s->late, 0u);
  }
  EXPECT_GT(master.gauge().sensor_faults(), 0u);
  EXPECT_GT(master.unknown().wrong_id, 0u);
}

TEST(MasterReceive, InWindowIsTheSyncWindows) {
  constexpr std::uint64_t kMax = ~std::uint64_t{0};
  Lcg r;
  for (int k = 0; k < 20000; ++k) {
    flexarm::hal::monitor::SyncWindow w{};
    w.have_sync = !r.one_in(8);
    const std::uint32_t shape = r.next() % 4;
    w.last_sync_ns = shape == 0 ? kMax - r.next() % 2'000'000 : shape == 1 ? r.next() % 3 : r.next() * 1000ull;
    w.window_ns = r.one_in(16) ? kMax - r.next() % 3 : r.next() % 2'000'000;
    // Around the SYNC and around the window's end, both sides, and the extremes.
    for (const std::uint64_t t : {w.last_sync_ns - 1, w.last_sync_ns, w.last_sync_ns + 1, w.last_sync_ns + w.window_ns,
                                  w.last_sync_ns + w.window_ns + 1, w.last_sync_ns + w.window_ns - 1, std::uint64_t{0},
                                  kMax, std::uint64_t{r.next()} << 20U})
      ASSERT_EQ(co::in_sync_window(w, t), w.in_window(t)) << w.last_sync_ns << " " << w.window_ns << " " << t;
  }
}
