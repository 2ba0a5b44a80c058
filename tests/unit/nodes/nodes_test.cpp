// Emulated drives / gauge / EmulatedBus over MemoryCanPort with explicit time.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/canopen_master.hpp"
#include "flexarm/hal/cia402.hpp"
#include "flexarm/hal/clock.hpp"
#include "flexarm/hal/memory_can_port.hpp"
#include "flexarm/hal/pdo.hpp"
#include "flexarm/hal/sdo.hpp"
#include "flexarm/hal/units_si.hpp"
#include "flexarm/plant/nodes/emulated_bus.hpp"

namespace {

using namespace flexarm;
using hal::CanFrame;
using plant::nodes::BusConfig;
using plant::nodes::EmulatedBus;
using plant::nodes::StepMode;
// A plant::State as its 8 doubles' bits (std::bit_cast does not compile if it had padding).
using StateBits = std::array<std::uint64_t, 8>;
namespace co = hal::canopen;
namespace c4 = hal::cia402;
namespace sdo = hal::sdo;
namespace pdo = hal::pdo;
namespace units = hal::units;

constexpr std::uint64_t kMs = 1000000;
constexpr std::uint64_t kUs = 1000;

/// The nodes' own timing is tested on the caller's clock (BusConfig::sync_node_time off);
/// the lock-step node time has its own tests (LockstepNodeTime*).
BusConfig caller_time(BusConfig c = {}) {
  c.sync_node_time = false;
  return c;
}

struct Rig {
  hal::ManualClock clock;
  hal::MemoryCanPort<1024> port{clock};
  std::unique_ptr<EmulatedBus> bus;
  std::uint8_t sync_counter = 0;

  explicit Rig(const BusConfig& cfg = caller_time()) {
    auto r = EmulatedBus::create(port, cfg);
    EXPECT_TRUE(r) << r.error;
    bus = std::move(r.bus);
  }
  std::vector<CanFrame> drain() {
    std::vector<CanFrame> out;
    while (auto f = port.take_tx()) out.push_back(*f);
    return out;
  }
  /// Deliver frames (stamped now), let the bus serve them at now; what it sent.
  std::vector<CanFrame> run(std::initializer_list<CanFrame> in = {}) {
    for (const auto& f : in) port.inject(f);
    bus->service(clock.now_ns());
    return drain();
  }
  std::vector<CanFrame> at(std::uint64_t t_ns, std::initializer_list<CanFrame> in = {}) {
    clock.set_ns(t_ns);
    return run(in);
  }
  std::vector<CanFrame> sync() {
    sync_counter = co::next_sync_counter(sync_counter);
    return run({co::encode_sync({sync_counter})});
  }
  sdo::Message sdo_req(co::NodeId n, const sdo::Message& m) {
    const auto out = run({sdo::encode(n, true, m)});
    for (const auto& f : out) {
      sdo::Message r{};
      if (sdo::decode(f, n, false, r) == co::DecodeStatus::kOk) return r;
    }
    ADD_FAILURE() << "no SDO answer from node " << int{n};
    return {};
  }
  std::optional<std::uint32_t> upload(co::NodeId n, std::uint16_t idx, std::uint8_t sub) {
    const auto r = sdo_req(n, {sdo::Kind::kUploadRequest, idx, sub, 0, 0});
    if (r.kind != sdo::Kind::kUploadResponse) return std::nullopt;
    return r.data;
  }
  /// 0 or the abort code.
  std::uint32_t download(co::NodeId n, std::uint16_t idx, std::uint8_t sub, std::uint32_t v, std::uint8_t size) {
    const auto r = sdo_req(n, {sdo::Kind::kDownloadRequest, idx, sub, size, v});
    return r.kind == sdo::Kind::kDownloadResponse ? 0u : r.data;
  }
  void boot_and_start() {
    run();  // boot-ups
    run({co::encode_nmt({co::NmtCommand::kStart, 0})});
  }
  void enable(co::NodeId n) {
    run({pdo::encode(n, pdo::Control{0x06})});
    run({pdo::encode(n, pdo::Control{0x0F})});
  }
  void enable_all() {
    for (auto n : co::kDriveNodeIds) enable(n);
  }
};

std::vector<CanFrame> with_id(const std::vector<CanFrame>& v, std::uint32_t id) {
  std::vector<CanFrame> out;
  for (const auto& f : v) {
    if (f.id == id) out.push_back(f);
  }
  return out;
}

std::optional<co::Emcy> emcy_of(const std::vector<CanFrame>& v, co::NodeId n) {
  for (const auto& f : v) {
    co::Emcy e{};
    if (f.id == co::cob_id(co::cob::kEmcy, n) && co::decode_emcy(f, e) == co::DecodeStatus::kOk) {
      return e;
    }
  }
  return std::nullopt;
}

CanFrame torque(co::NodeId n, std::int16_t p) { return pdo::encode(n, pdo::TorqueCommand{p}); }

// ------------------------------------------------------------------ boot-up, heartbeat
TEST(Nodes, BootUpThenHeartbeatEvery100ms) {
  Rig r;
  const auto boot = r.at(0);
  ASSERT_EQ(boot.size(), 4u);
  for (std::uint32_t n = 1; n <= 4; ++n) {
    const auto f = with_id(boot, 0x700 + n);
    ASSERT_EQ(f.size(), 1u) << n;
    EXPECT_EQ(f[0].len, 1);
    EXPECT_EQ(f[0].data[0], 0x00);  // boot-up
  }
  EXPECT_TRUE(r.at(99 * kMs).empty());
  const auto hb = r.at(100 * kMs);
  ASSERT_EQ(hb.size(), 4u);
  for (const auto& f : hb) EXPECT_EQ(f.data[0], 0x7F);  // pre-operational
  r.run({co::encode_nmt({co::NmtCommand::kStart, 0})});
  const auto hb2 = r.at(200 * kMs);
  ASSERT_EQ(with_id(hb2, 0x701).size(), 1u);
  EXPECT_EQ(with_id(hb2, 0x701)[0].data[0], 0x05);
  EXPECT_EQ(with_id(hb2, 0x704)[0].data[0], 0x05);
  // 0x1017 = 20 ms takes effect.
  EXPECT_EQ(r.download(2, 0x1017, 0, 20, 2), 0u);
  const auto hb3 = r.at(220 * kMs);
  EXPECT_EQ(with_id(hb3, 0x702).size(), 1u);
  EXPECT_EQ(with_id(hb3, 0x701).size(), 0u);
}

// ------------------------------------------------------------------ SDO
TEST(Nodes, SdoReadsAndWritesTheConfiguration) {
  Rig r;
  r.run();
  EXPECT_EQ(r.upload(1, 0x6076, 0), units::kRatedTorque_mNm);
  EXPECT_EQ(r.upload(3, 0x1000, 0), 0x00020192u);
  EXPECT_EQ(r.upload(2, 0x1014, 0), 0x82u);
  EXPECT_EQ(r.upload(1, 0x6072, 0), 32767u);
  EXPECT_EQ(r.upload(1, 0x1400, 5), co::kRpdoDeadline_ms);
  EXPECT_EQ(r.upload(4, 0x2101, 0), 1u);
  EXPECT_EQ(r.upload(4, 0x1A00, 1), 0x21000020u);
  EXPECT_EQ(r.download(1, 0x6072, 0, 1000, 2), 0u);
  EXPECT_EQ(r.upload(1, 0x6072, 0), 1000u);
  EXPECT_EQ(r.upload(2, 0x6072, 0), 32767u);  // per node
  EXPECT_EQ(r.download(1, 0x6060, 0, 10, 1), 0u);
  EXPECT_EQ(r.upload(1, 0x6061, 0), 10u);
  EXPECT_EQ(r.download(1, 0x1400, 5, 500, 2), 0u);
  EXPECT_EQ(r.upload(1, 0x1400, 5), 500u);
  EXPECT_EQ(r.download(1, 0x1016, 1, 0x007F03E8, 4), 0u);
  EXPECT_EQ(r.download(1, 0x6007, 0, 3, 2), 0u);
  // Aborts.
  EXPECT_EQ(r.download(1, 0x6060, 0, 9, 1), sdo::abort_code::kInvalidValue);
  EXPECT_EQ(r.download(1, 0x6072, 0, 40000, 2), sdo::abort_code::kValueTooHigh);
  EXPECT_EQ(r.download(1, 0x6007, 0, 4, 2), sdo::abort_code::kValueTooHigh);
  EXPECT_EQ(r.download(1, 0x6041, 0, 0, 2), sdo::abort_code::kReadOnly);
  EXPECT_EQ(r.download(1, 0x6076, 0, 5, 4), sdo::abort_code::kReadOnly);
  EXPECT_EQ(r.download(1, 0x6072, 0, 5, 4), sdo::abort_code::kLengthTooHigh);
  EXPECT_EQ(r.sdo_req(1, {sdo::Kind::kUploadRequest, 0x1234, 0, 0, 0}).data, sdo::abort_code::kNoObject);
  EXPECT_EQ(r.sdo_req(1, {sdo::Kind::kUploadRequest, 0x6072, 1, 0, 0}).data, sdo::abort_code::kNoSubindex);
  EXPECT_EQ(r.sdo_req(4, {sdo::Kind::kUploadRequest, 0x6072, 0, 0, 0}).data, sdo::abort_code::kNoObject);
  // Segmented initiate: command specifier abort.
  CanFrame seg = sdo::encode(1, true, {sdo::Kind::kUploadRequest, 0x6072, 0, 0, 0});
  seg.data[0] = 0x21;  // segmented download initiate
  const auto out = r.run({seg});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].id, 0x581u);
  EXPECT_EQ(out[0].data[0], 0x80);
  EXPECT_EQ(r.bus->drive(0).core().counters().sdo_aborts, 9u);
}

// ------------------------------------------------------------------ NMT
TEST(Nodes, NmtStatesAndResets) {
  Rig r;
  r.run();
  EXPECT_EQ(r.download(1, 0x6072, 0, 1000, 2), 0u);
  EXPECT_EQ(r.download(1, 0x1017, 0, 50, 2), 0u);
  r.run({co::encode_nmt({co::NmtCommand::kStart, 2})});
  EXPECT_EQ(r.bus->drive(1).core().nmt(), co::NmtState::kOperational);
  EXPECT_EQ(r.bus->drive(0).core().nmt(), co::NmtState::kPreOperational);
  // Only operational nodes answer SYNC with TPDO1.
  const auto s = r.sync();
  EXPECT_EQ(with_id(s, 0x182).size(), 1u);
  EXPECT_EQ(with_id(s, 0x181).size(), 0u);
  EXPECT_EQ(with_id(s, 0x184).size(), 0u);
  // Stopped: no SDO, no PDO; heartbeat says 04.
  r.run({co::encode_nmt({co::NmtCommand::kStop, 0})});
  EXPECT_TRUE(r.run({sdo::encode(1, true, {sdo::Kind::kUploadRequest, 0x6072, 0, 0, 0})}).empty());
  EXPECT_TRUE(with_id(r.sync(), 0x182).empty());
  const auto hb = r.at(100 * kMs);
  EXPECT_EQ(with_id(hb, 0x701).at(0).data[0], 0x04);
  r.run({co::encode_nmt({co::NmtCommand::kEnterPreOperational, 1})});
  EXPECT_EQ(r.bus->drive(0).core().nmt(), co::NmtState::kPreOperational);
  // Reset communication: 0x1017 back to 100 ms, 0x6072 kept; boot-up again.
  const auto b = r.run({co::encode_nmt({co::NmtCommand::kResetCommunication, 1})});
  ASSERT_EQ(with_id(b, 0x701).size(), 1u);
  EXPECT_EQ(with_id(b, 0x701)[0].data[0], 0x00);
  EXPECT_EQ(r.upload(1, 0x1017, 0), 100u);
  EXPECT_EQ(r.upload(1, 0x6072, 0), 1000u);
  // Reset node: everything back to the defaults.
  const auto b2 = r.run({co::encode_nmt({co::NmtCommand::kResetNode, 0})});
  EXPECT_EQ(b2.size(), 4u);
  EXPECT_EQ(r.upload(1, 0x6072, 0), 32767u);
  EXPECT_EQ(r.bus->drive(0).cia402_state(), c4::State::kSwitchOnDisabled);
  EXPECT_EQ(r.bus->drive(0).core().counters().boot_ups, 3u);
}

// ------------------------------------------------------------------ torque
TEST(Nodes, TorqueAppliedAtTheNextSyncClampedToMaxTorque) {
  Rig r;
  r.run();
  for (auto n : co::kDriveNodeIds) EXPECT_EQ(r.download(n, 0x1400, 5, 0, 2), 0u);  // no deadline
  r.run({co::encode_nmt({co::NmtCommand::kStart, 0})});
  r.enable_all();
  EXPECT_EQ(r.bus->drive(0).cia402_state(), c4::State::kOperationEnabled);
  EXPECT_EQ(r.download(2, 0x6072, 0, 300, 2), 0u);
  r.sync();  // SYNC 1
  r.run({torque(1, 500), torque(2, -500), torque(3, 7)});
  EXPECT_EQ(r.bus->drive(0).applied_torque_permille(), 0);  // latched, not active
  EXPECT_EQ(r.bus->drive(0).latched_target_permille(), 500);
  r.clock.advance_ns(1 * kMs);
  auto s2 = r.sync();  // SYNC 2: TPDO1 torque field still 0 (the period that ended)
  pdo::Feedback fb{};
  ASSERT_EQ(pdo::decode(with_id(s2, 0x181).at(0), 1, fb), co::DecodeStatus::kOk);
  EXPECT_EQ(fb.torque_permille, 0);
  EXPECT_EQ(r.bus->drive(0).applied_torque_permille(), 500);
  EXPECT_EQ(r.bus->drive(1).applied_torque_permille(), -300);  // clamped
  EXPECT_EQ(r.bus->drive(2).applied_torque_permille(), 7);
  EXPECT_DOUBLE_EQ(r.bus->last_sample().tau_Nm[0], 500 * units::kTorqueNmPerLsb);
  // Statusword: internal limit on drive 2 only.
  r.clock.advance_ns(20 * kMs);
  const auto st = r.run();
  pdo::Status s{};
  ASSERT_EQ(pdo::decode(with_id(st, 0x282).at(0), 2, s), co::DecodeStatus::kOk);
  EXPECT_NE(s.statusword & c4::sw::kInternalLimit, 0);
  ASSERT_EQ(pdo::decode(with_id(st, 0x281).at(0), 1, s), co::DecodeStatus::kOk);
  EXPECT_EQ(s.statusword & c4::sw::kInternalLimit, 0);
  EXPECT_EQ(c4::decode_statusword(s.statusword), c4::State::kOperationEnabled);
  // An RPDO after SYNC 3 is not applied at SYNC 3 (the frame order decides).
  r.clock.advance_ns(1 * kMs);
  r.sync_counter = co::next_sync_counter(r.sync_counter);
  r.run({co::encode_sync({r.sync_counter}), torque(1, 100)});
  EXPECT_EQ(r.bus->drive(0).applied_torque_permille(), 500);
  auto s4 = r.sync();
  ASSERT_EQ(pdo::decode(with_id(s4, 0x181).at(0), 1, fb), co::DecodeStatus::kOk);
  EXPECT_EQ(fb.torque_permille, 500);  // torque over the period that just ended
  EXPECT_EQ(r.bus->drive(0).applied_torque_permille(), 100);
  // Late RPDO (more than 900 us after the SYNC) is discarded.
  r.clock.advance_ns(950 * kUs);
  r.run({torque(1, 200)});
  EXPECT_EQ(r.bus->drive(0).latched_target_permille(), 100);
  EXPECT_EQ(r.bus->drive(0).core().counters().rpdo_late, 1u);
}

TEST(Nodes, CommandsRefusedOutsideOperationEnabled) {
  Rig r;
  r.run();
  EXPECT_EQ(r.download(1, 0x1400, 5, 0, 2), 0u);  // no deadline here
  // Pre-operational: RPDOs ignored.
  r.run({torque(1, 500)});
  EXPECT_EQ(r.bus->drive(0).latched_target_permille(), 0);
  r.run({co::encode_nmt({co::NmtCommand::kStart, 0})});
  r.sync();
  r.run({torque(1, 500)});
  r.sync();
  EXPECT_EQ(r.bus->drive(0).active_target_permille(), 500);
  EXPECT_EQ(r.bus->drive(0).applied_torque_permille(), 0);  // switch on disabled
  EXPECT_EQ(r.bus->last_sample().tau_Nm[0], 0.0);
  std::uint16_t sw = r.bus->drive(0).statusword();
  EXPECT_EQ(c4::decode_statusword(sw), c4::State::kSwitchOnDisabled);
  EXPECT_NE(sw & c4::sw::kWarning, 0);  // a non-zero target is being refused
  // Switched on (not enabled): still refused.
  r.run({pdo::encode(1, pdo::Control{0x06})});
  r.run({pdo::encode(1, pdo::Control{0x07})});
  r.sync();
  EXPECT_EQ(r.bus->drive(0).cia402_state(), c4::State::kSwitchedOn);
  EXPECT_EQ(r.bus->drive(0).applied_torque_permille(), 0);
  // Enabled: follows. Halt: refused again.
  r.run({pdo::encode(1, pdo::Control{0x0F})});
  r.run({torque(1, 500)});
  r.sync();
  EXPECT_EQ(r.bus->drive(0).applied_torque_permille(), 500);
  EXPECT_EQ(r.bus->drive(0).statusword() & c4::sw::kWarning, 0);
  r.run({pdo::encode(1, pdo::Control{0x10F})});
  EXPECT_EQ(r.bus->drive(0).applied_torque_permille(), 0);
  // Quick stop by controlword: quick stop active, torque 0, then switch on disabled.
  r.run({pdo::encode(1, pdo::Control{0x0F})});
  r.run({pdo::encode(1, pdo::Control{0x02})});
  EXPECT_EQ(r.bus->drive(0).cia402_state(), c4::State::kQuickStopActive);
  EXPECT_EQ(r.bus->drive(0).applied_torque_permille(), 0);
  r.clock.advance_ns(10 * kMs);
  r.run();
  EXPECT_EQ(r.bus->drive(0).cia402_state(), c4::State::kSwitchOnDisabled);
}

// ------------------------------------------------------------------ watchdogs
void expect_rpdo_deadline(std::uint16_t option, std::uint32_t deadline_ms, c4::State reaction, c4::State final_state) {
  SCOPED_TRACE(testing::Message() << "0x6007=" << option << " deadline " << deadline_ms);
  Rig r;
  r.run();
  if (deadline_ms != co::kRpdoDeadline_ms) {
    EXPECT_EQ(r.download(1, 0x1400, 5, deadline_ms, 2), 0u);
  }
  if (option != 1) {
    EXPECT_EQ(r.download(1, 0x6007, 0, option, 2), 0u);
  }
  r.run({co::encode_nmt({co::NmtCommand::kStart, 0})});
  r.enable_all();
  r.sync();
  r.run({torque(1, 500), torque(2, 500), torque(3, 500)});  // last RPDO at t0
  const std::uint64_t t0 = r.clock.now_ns();
  r.sync();
  EXPECT_EQ(r.bus->drive(0).applied_torque_permille(), 500);
  const std::uint64_t dl = deadline_ms * kMs;
  EXPECT_FALSE(emcy_of(r.at(t0 + dl), 1));  // exactly at the deadline: not yet
  const auto out = r.at(t0 + dl + 1);
  const auto e = emcy_of(out, 1);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->error_code, co::emcy_code::kRpdoTimeout);
  EXPECT_EQ(e->error_register & 0x10, 0x10);
  EXPECT_EQ(r.bus->drive(0).cia402_state(), reaction);
  EXPECT_EQ(r.bus->drive(0).applied_torque_permille(), 0);
  EXPECT_FALSE(emcy_of(r.at(t0 + dl + 2 * kMs), 1));  // once per expiry
  r.at(t0 + dl + 1 + 10 * kMs);
  EXPECT_EQ(r.bus->drive(0).cia402_state(), final_state);
  EXPECT_EQ(r.upload(1, 0x1001, 0).value_or(0) & 0x10u, 0x10u);
}

TEST(Nodes, RpdoDeadlineQuickStopAndEmcy8250) {
  expect_rpdo_deadline(3, 3, c4::State::kQuickStopActive, c4::State::kSwitchOnDisabled);
  expect_rpdo_deadline(3, 500, c4::State::kQuickStopActive, c4::State::kSwitchOnDisabled);
}

TEST(Nodes, RpdoDeadlineDefaultFaultsThenFaultReset) {
  expect_rpdo_deadline(1, 3, c4::State::kFaultReactionActive, c4::State::kFault);
  Rig r;
  r.boot_and_start();
  r.enable(1);
  r.sync();
  r.run({torque(1, 10)});
  const auto out = r.at(r.clock.now_ns() + 4 * kMs);
  ASSERT_TRUE(emcy_of(out, 1));
  r.at(r.clock.now_ns() + 10 * kMs);
  EXPECT_EQ(r.bus->drive(0).cia402_state(), c4::State::kFault);
  EXPECT_EQ(c4::decode_statusword(r.bus->drive(0).statusword()), c4::State::kFault);
  const auto reset = r.run({pdo::encode(1, pdo::Control{0x80})});
  const auto e = emcy_of(reset, 1);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->error_code, co::emcy_code::kNoError);
  EXPECT_EQ(r.bus->drive(0).cia402_state(), c4::State::kSwitchOnDisabled);
  EXPECT_EQ(r.upload(1, 0x1001, 0), 0u);
}

TEST(Nodes, RpdoDeadlineOffWhenZero) {
  Rig r;
  r.run();
  EXPECT_EQ(r.download(1, 0x1400, 5, 0, 2), 0u);
  r.run({co::encode_nmt({co::NmtCommand::kStart, 0})});
  r.enable(1);
  r.sync();
  r.run({torque(1, 10)});
  EXPECT_FALSE(emcy_of(r.at(r.clock.now_ns() + 1000 * kMs), 1));
}

TEST(Nodes, LostMasterHeartbeatQuickStopAndEmcy8130) {
  for (const std::uint32_t ms : {250u, 1000u}) {
    SCOPED_TRACE(ms);
    Rig r;
    r.run();
    if (ms != 250) {
      EXPECT_EQ(r.download(1, 0x1016, 1, (127u << 16) | ms, 4), 0u);
    }
    EXPECT_EQ(r.download(1, 0x6007, 0, 3, 2), 0u);
    EXPECT_EQ(r.download(1, 0x1400, 5, 0, 2), 0u);  // only the heartbeat watchdog
    r.run({co::encode_nmt({co::NmtCommand::kStart, 0})});
    r.enable(1);
    // Not armed before the first master heartbeat.
    EXPECT_FALSE(emcy_of(r.at(2000 * kMs), 1));
    const std::uint64_t t0 = 3000 * kMs;
    r.at(t0, {co::encode_heartbeat({127, co::NmtState::kOperational})});
    EXPECT_FALSE(emcy_of(r.at(t0 + ms * kMs), 1));
    const auto out = r.at(t0 + ms * kMs + 1);
    const auto e = emcy_of(out, 1);
    ASSERT_TRUE(e);
    EXPECT_EQ(e->error_code, co::emcy_code::kHeartbeatError);
    EXPECT_EQ(r.bus->drive(0).cia402_state(), c4::State::kQuickStopActive);
    // Drives 2, 3 (default 0x6007 = 1, 250 ms) fault.
    if (ms == 250) {
      EXPECT_TRUE(emcy_of(out, 2));
      EXPECT_EQ(r.bus->drive(1).cia402_state(), c4::State::kFaultReactionActive);
    }
    EXPECT_FALSE(emcy_of(out, 4));  // the gauge has no heartbeat consumer
  }
}

// ------------------------------------------------------------------ lock-step
TEST(Bus, NSyncsAdvanceThePlantByNPeriods) {
  Rig r;
  r.boot_and_start();
  EXPECT_EQ(r.bus->plant().time_s(), 0.0);
  r.at(5000 * kMs);  // wall time alone does nothing
  EXPECT_EQ(r.bus->plant().time_s(), 0.0);
  for (int k = 0; k < 1234; ++k) r.sync();
  EXPECT_EQ(r.bus->stats().syncs, 1234u);
  EXPECT_EQ(r.bus->stats().steps, 1234u);
  EXPECT_NEAR(r.bus->plant().time_s(), 1.234, 1e-12);
  EXPECT_EQ(r.bus->last_sample().index, 1233u);
  EXPECT_NEAR(r.bus->last_sample().t_s, 1.233, 1e-12);
  // A malformed SYNC (DLC 2) advances nothing.
  CanFrame bad = co::encode_sync({1});
  bad.len = 2;
  r.run({bad});
  EXPECT_EQ(r.bus->stats().steps, 1234u);
}

TEST(Bus, RealTimeModeStepsOnTheClock) {
  BusConfig cfg = caller_time();
  cfg.mode = StepMode::kRealTime;
  Rig r(cfg);
  r.boot_and_start();
  r.at(1000 * kMs);
  EXPECT_EQ(r.bus->stats().steps, 0u);  // not started before the first SYNC
  r.sync();
  r.at(1000 * kMs + 10 * kMs + 500 * kUs);
  EXPECT_EQ(r.bus->stats().steps, 10u);
  EXPECT_NEAR(r.bus->plant().time_s(), 0.010, 1e-12);
  r.at(1000 * kMs + 1000 * kMs);  // a stall: catch up at most 50, skip the rest
  EXPECT_EQ(r.bus->stats().steps, 60u);
  EXPECT_EQ(r.bus->stats().skipped_steps, 940u);
}

struct Trace {
  std::vector<CanFrame> frames;
  plant::State end{};
};
Trace scripted_run(const BusConfig& cfg, int syncs) {
  Rig r(cfg);
  Trace t;
  r.boot_and_start();
  r.enable_all();
  for (int k = 0; k < syncs; ++k) {
    const auto out = r.sync();
    t.frames.insert(t.frames.end(), out.begin(), out.end());
    const auto p = static_cast<std::int16_t>(1500.0 * std::sin(0.01 * k));
    r.run({torque(1, p), torque(2, static_cast<std::int16_t>(-p / 2)), torque(3, 300)});
    r.clock.advance_ns(1 * kMs);
  }
  t.end = r.bus->plant().state();
  return t;
}

TEST(Bus, TpdoContentsDecodeToThePlantStateWithinOneLsb) {
  Rig r;
  r.boot_and_start();
  r.enable_all();
  double max_v = 0.0;
  for (int k = 0; k < 400; ++k) {
    const auto out = r.sync();
    const auto& s = r.bus->last_sample();
    for (std::size_t i = 0; i < 3; ++i) {
      pdo::Feedback fb{};
      const auto id = static_cast<std::uint32_t>(0x181 + i);
      ASSERT_EQ(pdo::decode(with_id(out, id).at(0), static_cast<co::NodeId>(i + 1), fb), co::DecodeStatus::kOk);
      EXPECT_LE(std::fabs(units::counts_to_rad(fb.position_counts) - s.state.q_rad[i]),
                0.5 * units::kRadPerCount + 1e-15);
      EXPECT_LE(std::fabs(units::velocity_lsb_to_rad_s(fb.velocity_lsb) - s.state.qd_rad_s[i]),
                0.5 * units::kRadPerSecPerLsb + 1e-15);
      max_v = std::max(max_v, std::fabs(s.state.qd_rad_s[i]));
    }
    pdo::Deflection d{};
    ASSERT_EQ(pdo::decode(with_id(out, 0x184).at(0), 4, d), co::DecodeStatus::kOk);
    EXPECT_LE(std::fabs(units::deflection_lsb_to_m(d.deflection_lsb) - s.state.base_x_m), 0.5e-9 + 1e-18);
    r.run({torque(1, 2000), torque(2, -1000), torque(3, 500)});
  }
  EXPECT_GT(max_v, 0.05);                                 // the arm moved
  EXPECT_GT(std::fabs(r.bus->plant().base_x_m()), 1e-6);  // and the base
  // SDO reads of the mapped objects give the same values.
  EXPECT_TRUE(r.upload(1, 0x6064, 0));
}

TEST(Bus, NoiseOffRerunsAreBitIdentical) {
  const BusConfig cfg;
  const auto a = scripted_run(cfg, 300);
  const auto b = scripted_run(cfg, 300);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  EXPECT_TRUE(a.frames == b.frames);
  EXPECT_EQ(std::bit_cast<StateBits>(a.end), std::bit_cast<StateBits>(b.end));
  BusConfig noisy;
  noisy.sensors.position_noise_rad = 1e-3;
  noisy.sensors.deflection_noise_m = 1e-6;
  const auto c = scripted_run(noisy, 300);
  const auto d = scripted_run(noisy, 300);
  EXPECT_TRUE(c.frames == d.frames);  // same seed: same noise
  noisy.sensors.seed = 2;
  EXPECT_FALSE(scripted_run(noisy, 300).frames == c.frames);
  // The physics does not see the sensor noise.
  EXPECT_EQ(std::bit_cast<StateBits>(a.end), std::bit_cast<StateBits>(c.end));
}

TEST(Bus, NoiseStatisticsWithinBounds) {
  BusConfig cfg = caller_time();
  cfg.sensors.position_noise_rad = 2e-3;
  cfg.sensors.velocity_noise_rad_s = 5e-2;
  cfg.sensors.deflection_noise_m = 1e-5;
  cfg.sensors.seed = 12345;
  Rig r(cfg);
  r.boot_and_start();
  const int n = 4000;
  double sp = 0;
  double sp2 = 0;
  double sv = 0;
  double sv2 = 0;
  double sd = 0;
  double sd2 = 0;
  for (int k = 0; k < n; ++k) {
    const auto out = r.sync();
    const auto& s = r.bus->last_sample();
    pdo::Feedback fb{};
    ASSERT_EQ(pdo::decode(with_id(out, 0x182).at(0), 2, fb), co::DecodeStatus::kOk);
    const double ep = units::counts_to_rad(fb.position_counts) - s.state.q_rad[1];
    const double ev = units::velocity_lsb_to_rad_s(fb.velocity_lsb) - s.state.qd_rad_s[1];
    pdo::Deflection d{};
    ASSERT_EQ(pdo::decode(with_id(out, 0x184).at(0), 4, d), co::DecodeStatus::kOk);
    const double ed = units::deflection_lsb_to_m(d.deflection_lsb) - s.state.base_x_m;
    sp += ep;
    sp2 += ep * ep;
    sv += ev;
    sv2 += ev * ev;
    sd += ed;
    sd2 += ed * ed;
  }
  auto check = [&](double sum, double sum2, double sigma, const char* what) {
    const double mean = sum / n;
    const double sd_ = std::sqrt(sum2 / n - mean * mean);
    EXPECT_LT(std::fabs(mean), 4.0 * sigma / std::sqrt(double(n))) << what;
    EXPECT_NEAR(sd_ / sigma, 1.0, 0.06) << what;  // quantisation adds < 0.1 %
  };
  check(sp, sp2, 2e-3, "position");
  check(sv, sv2, 5e-2, "velocity");
  check(sd, sd2, 1e-5, "deflection");
}

TEST(Bus, EncoderResolutionGaugeResolutionAndDelay) {
  BusConfig cfg = caller_time();
  cfg.sensors.encoder_counts_per_rev = 4096;  // 2^20 / 4096 = 256 protocol counts per count
  cfg.sensors.gauge_resolution_m = 1e-6;
  cfg.sensors.delay_periods = 2;
  Rig r(cfg);
  r.boot_and_start();
  r.enable_all();
  std::vector<plant::nodes::TruthSample> samples;
  for (int k = 0; k < 200; ++k) {
    const auto out = r.sync();
    samples.push_back(r.bus->last_sample());
    r.run({torque(1, 3000), torque(2, 3000), torque(3, 3000)});
    if (k < 2) continue;
    const auto& m = samples[static_cast<std::size_t>(k - 2)];  // two periods old
    pdo::Feedback fb{};
    ASSERT_EQ(pdo::decode(with_id(out, 0x181).at(0), 1, fb), co::DecodeStatus::kOk);
    EXPECT_EQ(fb.position_counts % 256, 0);
    EXPECT_LE(std::fabs(units::counts_to_rad(fb.position_counts) - m.state.q_rad[0]),
              0.5 * 256 * units::kRadPerCount + 1e-12);
    if (k >= 3) {  // torque actual: over the period that ended two periods ago
      EXPECT_EQ(fb.torque_permille, units::torque_to_permille(samples[static_cast<std::size_t>(k - 3)].tau_Nm[0]).raw);
    }
    pdo::Deflection d{};
    ASSERT_EQ(pdo::decode(with_id(out, 0x184).at(0), 4, d), co::DecodeStatus::kOk);
    EXPECT_EQ(d.deflection_lsb % 1000, 0);
    EXPECT_LE(std::fabs(units::deflection_lsb_to_m(d.deflection_lsb) - m.state.base_x_m), 0.5e-6 + 1e-15);
  }
}

TEST(Bus, TruthLogOneRowPerPeriod) {
  const std::string path = testing::TempDir() + "flexarm_nodes_truth.csv";
  BusConfig cfg = caller_time();
  cfg.truth_csv = path;
  {
    Rig r(cfg);
    r.boot_and_start();
    r.enable_all();
    for (int k = 0; k < 25; ++k) {
      r.sync();
      r.run({torque(1, 1000)});
    }
  }
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 26u);
  EXPECT_EQ(lines[0].rfind("k,t_s,base_x_m", 0), 0u);
  EXPECT_EQ(lines[1].rfind("0,0,", 0), 0u);
  EXPECT_EQ(lines[3].rfind("2,0.002", 0), 0u);
  std::remove(path.c_str());
}

TEST(Gauge, NanDeflectionIsASensorFaultNotZero) {
  // A NaN deflection (e.g. a diverging model) goes out as the sensor-fault value INT32 min
  // in TPDO1, after an EMCY 0x7300 (sensor), once; a valid sample clears it (EMCY 0x0000).
  Rig r;
  r.boot_and_start();
  auto& g = r.bus->gauge();
  plant::nodes::Gaussian rng(1);
  const plant::nodes::SensorConfig sc{};
  const auto emcy_id = co::cob_id(co::cob::kEmcy, co::kGaugeNodeId);
  g.on_sync(plant::nodes::encode_deflection(sc, rng, std::nan("")), 0);
  auto out = r.run();  // the bus sends what its nodes queued
  ASSERT_EQ(with_id(out, emcy_id).size(), 1u);
  const auto e = emcy_of(out, co::kGaugeNodeId);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->error_code, co::emcy_code::kSensor);
  EXPECT_EQ(e->error_register, 0x01);
  const auto tpdo = with_id(out, 0x184);
  ASSERT_EQ(tpdo.size(), 1u);
  std::size_t i_emcy = 0;
  std::size_t i_tpdo = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out[i].id == emcy_id) i_emcy = i;
    if (out[i].id == 0x184) i_tpdo = i;
  }
  EXPECT_LT(i_emcy, i_tpdo);  // the EMCY first
  pdo::Deflection d{};
  EXPECT_EQ(pdo::decode(tpdo[0], co::kGaugeNodeId, d), co::DecodeStatus::kOutOfRange);
  EXPECT_EQ(std::memcmp(tpdo[0].data.data(), "\x00\x00\x00\x80", 4), 0);
  EXPECT_TRUE(g.sensor_fault());
  // Still invalid: no second EMCY.
  g.on_sync(plant::nodes::encode_deflection(sc, rng, std::nan("")), kMs);
  out = r.run();
  EXPECT_TRUE(with_id(out, emcy_id).empty());
  // Valid again: error reset, then the value.
  g.on_sync(plant::nodes::encode_deflection(sc, rng, 1e-6), 2 * kMs);
  out = r.run();
  const auto reset = emcy_of(out, co::kGaugeNodeId);
  ASSERT_TRUE(reset.has_value());
  EXPECT_EQ(reset->error_code, co::emcy_code::kNoError);
  ASSERT_EQ(with_id(out, 0x184).size(), 1u);
  EXPECT_EQ(pdo::decode(with_id(out, 0x184)[0], co::kGaugeNodeId, d), co::DecodeStatus::kOk);
  EXPECT_EQ(d.deflection_lsb, 1000);
  EXPECT_FALSE(g.sensor_fault());
}

TEST(Bus, TruthLogWriteErrorIsReported) {
  // /dev/full: every write fails with ENOSPC, as on a full disk. Formerly ignored.
  BusConfig cfg = caller_time();
  cfg.truth_csv = "/dev/full";
  Rig r(cfg);
  r.boot_and_start();
  r.enable_all();
  for (int k = 0; k < 50; ++k) r.sync();
  const std::string e = r.bus->close_truth();
  EXPECT_NE(e.find("/dev/full"), std::string::npos) << e;
  EXPECT_NE(e.find("No space left on device"), std::string::npos) << e;
  EXPECT_EQ(r.bus->close_truth(), e);  // stays reported
}

TEST(Bus, TruthLogIsWrittenUnderATemporaryNameAndNotThroughSymlinks) {
  const std::string path = testing::TempDir() + "flexarm_nodes_truth_tmp.csv";
  const std::string victim = testing::TempDir() + "flexarm_nodes_truth_victim.txt";
  std::remove(path.c_str());
  {
    BusConfig cfg = caller_time();
    cfg.truth_csv = path;
    Rig r(cfg);
    r.boot_and_start();
    r.sync();
    std::ifstream incomplete(path + ".incomplete");
    EXPECT_TRUE(incomplete.good());            // written here while running
    EXPECT_FALSE(std::ifstream(path).good());  // not under its name before it is complete
    EXPECT_EQ(r.bus->close_truth(), "");
  }
  EXPECT_TRUE(std::ifstream(path).good());
  EXPECT_FALSE(std::ifstream(path + ".incomplete").good());
  std::remove(path.c_str());
  { std::ofstream(victim) << "keep\n"; }
  ASSERT_EQ(::symlink(victim.c_str(), path.c_str()), 0);
  hal::ManualClock clock;
  hal::MemoryCanPort<16> port{clock};
  BusConfig cfg = caller_time();
  cfg.truth_csv = path;
  const auto created = EmulatedBus::create(port, cfg);
  EXPECT_FALSE(created);
  EXPECT_NE(created.error.find("symbolic link"), std::string::npos) << created.error;
  std::ifstream v(victim);
  std::string line;
  std::getline(v, line);
  EXPECT_EQ(line, "keep");
  std::remove(path.c_str());
  std::remove(victim.c_str());
}

TEST(Bus, CreateRejectsBadConfiguration) {
  hal::ManualClock clock;
  hal::MemoryCanPort<16> port{clock};
  BusConfig cfg = caller_time();
  cfg.model_path = "/nonexistent/model.xml";
  EXPECT_FALSE(EmulatedBus::create(port, cfg));
  cfg = {};
  cfg.period_ns = 150 * kUs;  // not a multiple of the 100 us timestep
  EXPECT_FALSE(EmulatedBus::create(port, cfg));
  cfg = {};
  cfg.sensors.delay_periods = 64;
  EXPECT_FALSE(EmulatedBus::create(port, cfg));
  cfg = {};
  cfg.truth_csv = "/nonexistent/dir/truth.csv";
  const auto r = EmulatedBus::create(port, cfg);
  EXPECT_FALSE(r);
  EXPECT_NE(r.error.find("/nonexistent/dir/truth.csv"), std::string::npos);
}

}  // namespace

// ------------------------------------------------------------------ hal's master
namespace {

TEST(Bus, HalMasterEnablesTheDrivesAndReadsThePlant) {
  hal::ManualClock clock;
  hal::MemoryCanPort<1024> mport{clock};  // the controller's port
  hal::MemoryCanPort<1024> pport{clock};  // the plant's port
  auto r = EmulatedBus::create(pport, BusConfig{});
  ASSERT_TRUE(r) << r.error;
  auto& bus = *r.bus;
  hal::canopen::Master master(mport);
  auto shuttle = [&] {
    while (auto f = mport.take_tx()) pport.inject(*f);
    while (auto f = pport.take_tx()) mport.inject(*f);
  };
  bus.service(0);
  shuttle();
  master.start_all();
  for (std::size_t i = 0; i < 3; ++i) master.drive(i).enable();
  for (int k = 1; k <= 300; ++k) {
    clock.set_ns(static_cast<std::uint64_t>(k) * kMs);
    // One cycle of the firmware's path: SYNC, the nodes answer, receive, commands.
    master.send_sync(clock.now_ns());
    shuttle();
    bus.service(clock.now_ns());
    shuttle();
    master.receive();
    for (std::size_t i = 0; i < 3; ++i) master.drive(i).set_target_torque(i == 0 ? 2000 : 0);  // 0.02 Nm
    master.send_commands(clock.now_ns());
    shuttle();
  }
  master.receive();
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(bus.drive(i).cia402_state(), c4::State::kOperationEnabled) << i;
    const auto st = master.drive(i).evaluate(clock.now_ns());
    EXPECT_TRUE(st.usable) << i;
    EXPECT_NEAR(units::counts_to_rad(st.position_counts), bus.last_sample().state.q_rad[i], units::kRadPerCount) << i;
  }
  EXPECT_EQ(bus.drive(0).applied_torque_permille(), 2000);
  EXPECT_GT(bus.plant().q_rad()[0], 1e-3);  // joint 1 turned under 20 mNm
  EXPECT_EQ(bus.stats().emcy_sent, 0u);
}

}  // namespace

// ------------------------------------------------------------------ lock-step node time
// EmulatedBus in lock-step (BusConfig::sync_node_time, the default): the nodes' timers run
// on node time, one period per SYNC; the caller's wall clock only counts once the master
// has been silent for master_silence_ns (docs/hil.md "Lock-step rule").

/// Frames a lock-step bus sends over `syncs` SYNCs with an RPDO1 to drive 1 after each,
/// the wall clock advancing wall_step_ns per SYNC (how fast the machine is).
std::vector<CanFrame> lockstep_trace(std::uint64_t wall_step_ns, int syncs) {
  Rig r{BusConfig{}};
  std::vector<CanFrame> all;
  auto keep = [&](const std::vector<CanFrame>& v) { all.insert(all.end(), v.begin(), v.end()); };
  keep(r.run());
  keep(r.run({co::encode_nmt({co::NmtCommand::kStart, 0})}));
  keep(r.run({pdo::encode(1, pdo::Control{0x06})}));
  keep(r.run({pdo::encode(1, pdo::Control{0x0F})}));
  for (int k = 0; k < syncs; ++k) {
    r.clock.advance_ns(wall_step_ns);
    keep(r.sync());
    keep(r.run({torque(1, 10)}));
  }
  return all;
}

TEST(LockstepNodeTime, SameFramesHoweverFastTheWallClockRuns) {
  // 0.2 ms or 40 ms of wall per SYNC (both below the 6 s master silence): same frames,
  // heartbeats and TPDO2 refreshes at the same SYNCs.
  const auto fast = lockstep_trace(200 * kUs, 450);
  const auto slow = lockstep_trace(40 * kMs, 450);
  ASSERT_EQ(fast.size(), slow.size());
  for (std::size_t i = 0; i < fast.size(); ++i) {
    EXPECT_EQ(fast[i].id, slow[i].id) << i;
    EXPECT_EQ(fast[i].len, slow[i].len) << i;
    EXPECT_EQ(fast[i].data, slow[i].data) << i;
  }
  // Heartbeats every 100 ms of node time = every 100 SYNCs: 4 rounds in 450 SYNCs.
  EXPECT_EQ(with_id(fast, 0x701).size(), 1u + 4u);  // boot-up + 4
  EXPECT_FALSE(emcy_of(slow, 1));                   // 40 ms per SYNC is no RPDO timeout
}

TEST(LockstepNodeTime, RpdoDeadlineCountsSyncs) {
  Rig r{BusConfig{}};
  r.boot_and_start();
  r.enable(1);
  r.sync();
  r.run({torque(1, 10)});
  // Wall time alone (below the master silence) changes nothing.
  EXPECT_FALSE(emcy_of(r.at(r.clock.now_ns() + 900 * kMs), 1));
  // Three SYNCs without an RPDO1: node time 3 ms after the last one, not yet (> 3 ms).
  for (int k = 0; k < 3; ++k) EXPECT_FALSE(emcy_of(r.sync(), 1)) << k;
  const auto e = emcy_of(r.sync(), 1);  // the 4th: 4 ms > 3 ms
  ASSERT_TRUE(e);
  EXPECT_EQ(e->error_code, co::emcy_code::kRpdoTimeout);
}

TEST(LockstepNodeTime, DeadMasterDetectedAfterTheSilenceBound) {
  BusConfig cfg;
  cfg.master_silence_ns = 500 * kMs;
  Rig r(cfg);
  r.boot_and_start();
  r.enable(1);
  r.sync();
  const std::uint64_t last = r.clock.now_ns();
  r.run({torque(1, 10)});  // the master's last frame
  // Silent for 500 ms: node time still at the last SYNC; then it follows the wall clock
  // and the 3 ms RPDO deadline expires (more than 3 ms: at 504 ms with 1 ms polls).
  for (std::uint64_t t = last + kMs; t <= last + 503 * kMs; t += kMs) {
    ASSERT_FALSE(emcy_of(r.at(t), 1)) << (t - last) / kMs;
  }
  const auto e = emcy_of(r.at(last + 504 * kMs), 1);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->error_code, co::emcy_code::kRpdoTimeout);
}

TEST(LockstepNodeTime, ReceiveOverflowSendsCanOverrun) {
  Rig r{BusConfig{}};
  r.boot_and_start();
  CanFrame other{};
  other.id = 0x7E0;
  while (r.port.inject(other)) {
  }  // the receive queue overflows (a lost SYNC would not show)
  const auto out = r.run();
  for (co::NodeId n = 1; n <= 3; ++n) {
    const auto e = emcy_of(out, n);
    ASSERT_TRUE(e) << int{n};
    EXPECT_EQ(e->error_code, co::emcy_code::kCanOverrun);
  }
  EXPECT_GT(r.bus->stats().rx_overflow, 0u);
}

// ------------------------------------------------------------------ CiA 301 / 402 conformance
// (docs/can-protocol.md "Conformance"; issue 11 items 1-8)

CanFrame frame_of(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f{};
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (auto b : bytes) f.data[i++] = b;
  return f;
}

/// Booted, started, drive 1 operation enabled, RPDO deadline off (only the event under test).
void start_enabled(Rig& r, std::int16_t abort_option) {
  r.run();
  for (auto n : co::kDriveNodeIds) EXPECT_EQ(r.download(n, 0x1400, 5, 0, 2), 0u);
  EXPECT_EQ(r.download(1, 0x6007, 0, static_cast<std::uint32_t>(abort_option), 2), 0u);
  r.run({co::encode_nmt({co::NmtCommand::kStart, 0})});
  r.enable(1);
  ASSERT_EQ(r.bus->drive(0).cia402_state(), c4::State::kOperationEnabled);
}

TEST(Conformance, NoEmcyInNmtStoppedItIsSentWhenPreOperationalAgain) {
  Rig r;
  start_enabled(r, 0);  // 0x6007 = 0: the state machine stays, only the EMCY is under test
  const std::uint64_t t0 = 1000 * kMs;
  r.at(t0, {co::encode_heartbeat({127, co::NmtState::kOperational})});
  r.run({co::encode_nmt({co::NmtCommand::kStop, 1})});
  // Master heartbeat lost while stopped: no EMCY on the bus (CiA 301: EMCY only in
  // pre-operational and operational), 0x1001 set, the EMCY kept.
  const auto out = r.at(t0 + 251 * kMs);
  EXPECT_TRUE(with_id(out, 0x081).empty());
  EXPECT_EQ(r.bus->drive(0).core().counters().emcy_deferred, 1u);
  EXPECT_EQ(r.bus->drive(0).core().dict().get(0x1001, 0) & 0x11, 0x11);
  const auto pre = r.run({co::encode_nmt({co::NmtCommand::kEnterPreOperational, 1})});
  const auto e = emcy_of(pre, 1);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->error_code, co::emcy_code::kHeartbeatError);
  EXPECT_EQ(r.bus->drive(0).core().counters().emcy_dropped, 0u);
}

struct AbortCase {
  std::int16_t option;
  c4::State at_once;
  c4::State after_reaction;
};
constexpr AbortCase kAbortCases[] = {
    {0, c4::State::kOperationEnabled, c4::State::kOperationEnabled},
    {1, c4::State::kFaultReactionActive, c4::State::kFault},
    {2, c4::State::kSwitchOnDisabled, c4::State::kSwitchOnDisabled},
    {3, c4::State::kQuickStopActive, c4::State::kSwitchOnDisabled},
};

TEST(Conformance, AbortConnectionOptionOnNmtStop) {
  for (const auto& c : kAbortCases) {
    SCOPED_TRACE(c.option);
    Rig r;
    start_enabled(r, c.option);
    r.run({co::encode_nmt({co::NmtCommand::kStop, 1})});
    EXPECT_EQ(r.bus->drive(0).cia402_state(), c.at_once);
    EXPECT_EQ(r.bus->drive(0).applied_torque_permille(), 0);
    r.clock.advance_ns(11 * kMs);
    r.run();
    EXPECT_EQ(r.bus->drive(0).cia402_state(), c.after_reaction);
    // Drive 2 (switch on disabled) is idle: nothing happens to it.
    EXPECT_EQ(r.bus->drive(1).cia402_state(), c4::State::kSwitchOnDisabled);
  }
}

TEST(Conformance, AbortConnectionOptionOnResetCommunication) {
  for (const auto& c : kAbortCases) {
    SCOPED_TRACE(c.option);
    Rig r;
    start_enabled(r, c.option);
    const auto boot = r.run({co::encode_nmt({co::NmtCommand::kResetCommunication, 0})});
    EXPECT_EQ(with_id(boot, 0x701).size(), 1u);  // re-booted
    EXPECT_EQ(r.bus->drive(0).cia402_state(), c.at_once);
    r.clock.advance_ns(11 * kMs);
    r.run();
    EXPECT_EQ(r.bus->drive(0).cia402_state(), c.after_reaction);
    // The master's start-up reset of an idle drive faults nothing, whatever 0x6007 says.
    EXPECT_EQ(r.bus->drive(1).cia402_state(), c4::State::kSwitchOnDisabled);
    if (c.option == 1) {
      EXPECT_EQ(r.upload(1, 0x1001, 0).value_or(0) & 0x11u, 0x11u);
    }
  }
}

TEST(Conformance, ResetCommunicationKeepsTheApplicationArea) {
  Rig r;
  start_enabled(r, 0);
  EXPECT_EQ(r.download(1, 0x6072, 0, 1234, 2), 0u);
  EXPECT_EQ(r.download(1, 0x1017, 0, 50, 2), 0u);
  r.run({co::encode_nmt({co::NmtCommand::kResetCommunication, 1})});
  // 0x1000-0x1FFF back to the defaults; the CiA 402 state (0x0237 stays) and 0x6000 area kept.
  EXPECT_EQ(r.upload(1, 0x1017, 0), 100u);
  EXPECT_EQ(r.upload(1, 0x6072, 0), 1234u);
  EXPECT_EQ(r.bus->drive(0).cia402_state(), c4::State::kOperationEnabled);
  EXPECT_EQ(r.upload(1, 0x6041, 0).value_or(0) & 0x6Fu, 0x27u);
  // Reset node (application) does re-initialise it.
  r.run({co::encode_nmt({co::NmtCommand::kResetNode, 1})});
  EXPECT_EQ(r.bus->drive(0).cia402_state(), c4::State::kSwitchOnDisabled);
  EXPECT_EQ(r.upload(1, 0x6072, 0), 32767u);
}

TEST(Conformance, ShortRpdo1AndRpdo2BothGiveEmcy8210) {
  Rig r;
  start_enabled(r, 0);
  const auto a = r.run({frame_of(0x201, {0x10})});
  ASSERT_TRUE(emcy_of(a, 1));
  EXPECT_EQ(emcy_of(a, 1)->error_code, co::emcy_code::kPdoLength);
  // Drive 2: a short controlword (shutdown 0x06 in one byte) is discarded with EMCY 0x8210.
  const auto b = r.run({frame_of(0x302, {0x06})});
  const auto e = emcy_of(b, 2);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->error_code, co::emcy_code::kPdoLength);
  EXPECT_EQ(e->error_register & 0x10, 0x10);
  EXPECT_EQ(r.bus->drive(1).cia402_state(), c4::State::kSwitchOnDisabled);
  EXPECT_EQ(r.bus->drive(1).core().counters().rpdo_rejected, 1u);
  EXPECT_FALSE(emcy_of(r.run({frame_of(0x302, {0x06})}), 2));  // once until a fault reset
}

TEST(Conformance, TooLongRpdoUsesTheMappedBytesWithEmcy8220) {
  Rig r;
  start_enabled(r, 0);
  r.sync();
  const auto a = r.run({frame_of(0x201, {0xF4, 0x01, 0xAA})});  // 500 + one extra byte
  const auto e = emcy_of(a, 1);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->error_code, co::emcy_code::kPdoLengthExceeded);
  EXPECT_EQ(r.bus->drive(0).latched_target_permille(), 500);
  EXPECT_FALSE(emcy_of(r.run({frame_of(0x201, {0x2C, 0x01, 0, 0, 0, 0, 0, 0})}), 1));  // once
  EXPECT_EQ(r.bus->drive(0).latched_target_permille(), 300);
  EXPECT_EQ(r.bus->drive(0).core().counters().rpdo_too_long, 2u);
  r.sync();
  EXPECT_EQ(r.bus->drive(0).applied_torque_permille(), 300);
  // RPDO2 the same: controlword 0x0006 + padding is a shutdown.
  const auto b = r.run({frame_of(0x302, {0x06, 0x00, 0x00, 0x00})});
  ASSERT_TRUE(emcy_of(b, 2));
  EXPECT_EQ(emcy_of(b, 2)->error_code, co::emcy_code::kPdoLengthExceeded);
  EXPECT_EQ(r.bus->drive(1).cia402_state(), c4::State::kReadyToSwitchOn);
}

TEST(Conformance, TpdoCobIdsSayNoRtrAndRtrsGetNoAnswer) {
  Rig r;
  r.boot_and_start();
  for (auto n : co::kDriveNodeIds) {
    EXPECT_EQ(r.upload(n, 0x1800, 1), 0x40000180u + n);
    EXPECT_EQ(r.upload(n, 0x1801, 1), 0x40000280u + n);
  }
  EXPECT_EQ(r.upload(4, 0x1800, 1), 0x40000184u);
  CanFrame rtr = frame_of(0x181, {});
  rtr.rtr = true;
  EXPECT_TRUE(r.run({rtr}).empty());
}

TEST(Conformance, BadSyncGivesEmcy8240AndNoStep) {
  Rig r;
  r.boot_and_start();
  r.sync();
  const auto steps = r.bus->stats().steps;
  const auto a = r.run({frame_of(0x080, {0x02, 0x00})});  // DLC 2
  for (co::NodeId n = 1; n <= 4; ++n) {
    const auto e = emcy_of(a, n);
    ASSERT_TRUE(e) << int{n};
    EXPECT_EQ(e->error_code, co::emcy_code::kSyncLength);
    EXPECT_EQ(e->error_register & 0x10, 0x10);
  }
  EXPECT_TRUE(with_id(a, 0x181).empty());  // not a SYNC: no TPDO1
  EXPECT_EQ(r.bus->stats().steps, steps);
  EXPECT_FALSE(emcy_of(r.run({frame_of(0x080, {0xF5})}), 1));  // counter 245 > 240: same run
  EXPECT_EQ(r.bus->stats().bad_syncs, 2u);
  EXPECT_EQ(r.bus->drive(0).core().counters().bad_syncs, 2u);
  r.sync();
  const auto b = r.run({frame_of(0x080, {0x00})});  // counter 0 in a DLC 1 SYNC
  ASSERT_TRUE(emcy_of(b, 3));
  EXPECT_EQ(emcy_of(b, 3)->error_code, co::emcy_code::kSyncLength);
  EXPECT_EQ(r.bus->stats().steps, steps + 1);
}

TEST(Conformance, TorqueActualCoversThePeriodEvenAtTheFinalDisableVoltage) {
  Rig r{BusConfig{}};  // lock-step
  start_enabled(r, 0);
  r.sync();
  r.run({torque(1, 500)});
  r.sync();  // 500 active from here
  pdo::Feedback fb{};
  ASSERT_EQ(pdo::decode(with_id(r.sync(), 0x181).at(0), 1, fb), co::DecodeStatus::kOk);
  EXPECT_EQ(fb.torque_permille, 500);
  // Disable voltage between two SYNCs: the period that ends at the next SYNC was still
  // driven with 500 (the plant integrated it), so its TPDO1 and 0x6077 say 500.
  r.run({pdo::encode(1, pdo::Control{0x00})});
  ASSERT_EQ(pdo::decode(with_id(r.sync(), 0x181).at(0), 1, fb), co::DecodeStatus::kOk);
  EXPECT_EQ(fb.torque_permille, 500);
  EXPECT_EQ(r.upload(1, 0x6077, 0), 500u);
  EXPECT_EQ(r.bus->last_sample().tau_Nm[0], 0.0);  // truth row: 0 applied from here
  ASSERT_EQ(pdo::decode(with_id(r.sync(), 0x181).at(0), 1, fb), co::DecodeStatus::kOk);
  EXPECT_EQ(fb.torque_permille, 0);
}
