// A few thousand pseudo-random frames through every decoder and the master: no crash,
// every frame either accepted or counted as rejected, accepted frames re-encode to the
// same bytes. (tests/fuzz/frame_decoders_fuzz.cpp is the libFuzzer version.)
#include <gtest/gtest.h>

#include <cstdint>

#include "flexarm/hal/canopen_master.hpp"
#include "flexarm/hal/memory_can_port.hpp"
#include "flexarm/canopen_slave/object_dictionary.hpp"
#include "flexarm/canopen_slave/sdo_server.hpp"
#include "flexarm/hal/sdo.hpp"

namespace co = flexarm::hal::canopen;
namespace pdo = flexarm::hal::pdo;
namespace sdo = flexarm::hal::sdo;
namespace od = flexarm::slave::od;
using flexarm::hal::CanFrame;

namespace {
struct Lcg {  // deterministic, no <random> state to seed
  std::uint64_t s = 0x9E3779B97F4A7C15ull;
  std::uint32_t next() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<std::uint32_t>(s >> 33);
  }
};
CanFrame random_frame(Lcg& r) {
  CanFrame f{};
  const std::uint32_t pick = r.next() % 4;
  // Mostly ids near the ones we decode, sometimes anything (including > 11 bit).
  static constexpr std::uint32_t kBases[] = {0x000, 0x080, 0x180, 0x200, 0x280, 0x300, 0x580, 0x600, 0x700};
  f.id = pick == 0 ? r.next() % 0x1000 : kBases[r.next() % 9] + r.next() % 6;
  f.len = static_cast<std::uint8_t>(r.next() % 10);  // includes invalid 9 for classical
  if (r.next() % 16 == 0) f.len = static_cast<std::uint8_t>(r.next() % 65);
  f.rtr = r.next() % 32 == 0;
  f.fd = f.len > 8;
  for (auto& b : f.data) b = static_cast<std::uint8_t>(r.next());
  return f;
}
}  // namespace

TEST(RandomFrames, DecodersNeverCrashAndReencodeExactly) {
  Lcg r;
  od::Dictionary dict{od::drive_entries(), 2};
  flexarm::slave::SdoServer server{dict};
  sdo::Client client{};
  std::uint64_t ok = 0;
  std::uint64_t rejected = 0;
  for (int i = 0; i < 5000; ++i) {
    const CanFrame f = random_frame(r);
    co::NmtMessage nmt{};
    co::Sync sync{};
    co::Heartbeat hb{};
    co::Emcy emcy{};
    pdo::TorqueCommand tc{};
    pdo::Control ctl{};
    pdo::Feedback fb{};
    pdo::Status st{};
    pdo::Deflection dfl{};
    sdo::Message sm{};
    auto tally = [&](co::DecodeStatus s) {
      (s == co::DecodeStatus::kOk ? ok : rejected)++;
      return s;
    };
    auto same = [&](const CanFrame& g) {
      EXPECT_EQ(g.id, f.id);
      EXPECT_EQ(g.len, f.len);
      for (std::size_t k = 0; k < g.len; ++k) EXPECT_EQ(g.data[k], f.data[k]);
    };
    if (tally(co::decode_nmt(f, nmt)) == co::DecodeStatus::kOk) same(co::encode_nmt(nmt));
    if (tally(co::decode_sync(f, sync)) == co::DecodeStatus::kOk) same(co::encode_sync(sync));
    if (tally(co::decode_heartbeat(f, hb)) == co::DecodeStatus::kOk) same(co::encode_heartbeat(hb));
    if (tally(co::decode_emcy(f, emcy)) == co::DecodeStatus::kOk) same(co::encode_emcy(emcy));
    const auto node = static_cast<co::NodeId>(f.id & 0x7F);
    if (tally(pdo::decode(f, node, tc)) == co::DecodeStatus::kOk) same(pdo::encode(node, tc));
    if (tally(pdo::decode(f, node, ctl)) == co::DecodeStatus::kOk) same(pdo::encode(node, ctl));
    if (tally(pdo::decode(f, node, fb)) == co::DecodeStatus::kOk) same(pdo::encode(node, fb));
    if (tally(pdo::decode(f, node, st)) == co::DecodeStatus::kOk) same(pdo::encode(node, st));
    if (tally(pdo::decode(f, node, dfl)) == co::DecodeStatus::kOk) same(pdo::encode(node, dfl));
    tally(sdo::decode(f, node, true, sm));
    (void)server.handle(f);
    (void)client.on_frame(f);
  }
  EXPECT_GT(ok, 100u);
  EXPECT_GT(rejected, 1000u);
  EXPECT_EQ(server.stats().accepted + server.stats().rejected() > 0, true);
}

TEST(RandomFrames, MasterCountsEverything) {
  Lcg r;
  flexarm::hal::ManualClock clock;
  flexarm::hal::MemoryCanPort<64> port{clock};
  co::Master master{port};
  std::uint64_t injected = 0;
  for (int i = 0; i < 4000; ++i) {
    clock.advance_ns(50'000);
    if (i % 20 == 0) {
      master.send_sync(clock.now_ns());
      master.send_commands(clock.now_ns());
    }
    while (port.take_tx()) {
    }
    if (port.inject(random_frame(r))) ++injected;
    if (i % 8 == 0) master.receive();
  }
  master.receive();
  std::uint64_t seen = master.unknown().wrong_id;
  for (std::size_t d = 0; d < 3; ++d) {
    seen += master.drive(d).stats().accepted + master.drive(d).stats().rejected();
  }
  seen += master.gauge().stats().accepted + master.gauge().stats().rejected();
  // SYNC (0x080) and NMT (0x000) only another master sends: counted apart.
  seen += master.foreign_syncs() + master.foreign_nmt();
  // SDO responses (0x581..0x584) are not claimed by the devices: counted as unknown.
  EXPECT_EQ(seen, injected);
}
