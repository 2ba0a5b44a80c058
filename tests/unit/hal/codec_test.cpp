// Golden frames: every expected byte below is written by hand from CiA 301 / CiA 402 and
// docs/can-protocol.md, not produced by the code under test.
#include <gtest/gtest.h>

#include <array>
#include <initializer_list>
#include <limits>

#include "golden_frame.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/canopen_master.hpp"
#include "flexarm/hal/pdo.hpp"
#include "flexarm/hal/units_si.hpp"

namespace co = flexarm::hal::canopen;
namespace pdo = flexarm::hal::pdo;
namespace units = flexarm::hal::units;
using co::DecodeStatus;
using flexarm::hal::CanFrame;

namespace {
using flexarm::test::frame;
}  // namespace

TEST(Cob, ClassifyPredefinedSet) {
  EXPECT_EQ(co::classify(0x000).kind, co::CobKind::kNmt);
  EXPECT_EQ(co::classify(0x080).kind, co::CobKind::kSync);
  EXPECT_EQ(co::classify(0x081).kind, co::CobKind::kEmcy);
  EXPECT_EQ(co::classify(0x183).kind, co::CobKind::kTpdo1);
  EXPECT_EQ(co::classify(0x183).node, 3);
  EXPECT_EQ(co::classify(0x202).kind, co::CobKind::kRpdo1);
  EXPECT_EQ(co::classify(0x281).kind, co::CobKind::kTpdo2);
  EXPECT_EQ(co::classify(0x301).kind, co::CobKind::kRpdo2);
  EXPECT_EQ(co::classify(0x584).kind, co::CobKind::kSdoTx);
  EXPECT_EQ(co::classify(0x604).kind, co::CobKind::kSdoRx);
  EXPECT_EQ(co::classify(0x77F).kind, co::CobKind::kHeartbeat);
  EXPECT_EQ(co::classify(0x700).kind, co::CobKind::kUnknown);  // node 0
  EXPECT_EQ(co::classify(0x800).kind, co::CobKind::kUnknown);  // > 11 bit
  EXPECT_EQ(co::classify(0x7E5).kind, co::CobKind::kUnknown);  // LSS, not predefined here
}

// Every 11-bit id (and the first ids past them): classify's table gives what the
// predefined connection set says, written out here independently of canopen.hpp.
TEST(Cob, ClassifyEveryIdAsThePredefinedSet) {
  using K = co::CobKind;
  const std::array<K, 16> by_function{K::kUnknown, K::kEmcy,    K::kUnknown,   K::kTpdo1,  K::kRpdo1, K::kTpdo2,
                                      K::kRpdo2,   K::kTpdo3,   K::kRpdo3,     K::kTpdo4,  K::kRpdo4, K::kSdoTx,
                                      K::kSdoRx,   K::kUnknown, K::kHeartbeat, K::kUnknown};
  for (std::uint32_t id = 0; id < 0x810; ++id) {
    K kind = K::kUnknown;
    std::uint32_t node = 0;
    if (id == 0x000) {
      kind = K::kNmt;
    } else if (id == 0x080) {
      kind = K::kSync;
    } else if (id <= 0x7FF && (id & 0x7F) != 0 && by_function[id >> 7] != K::kUnknown) {
      kind = by_function[id >> 7];
      node = id & 0x7F;
    }
    const co::CobInfo info = co::classify(id);
    EXPECT_EQ(info.kind, kind) << std::hex << id;
    EXPECT_EQ(info.node, node) << std::hex << id;
  }
}

TEST(Nmt, GoldenAndRoundTrip) {
  EXPECT_EQ(co::encode_nmt({co::NmtCommand::kStart, 0}), frame(0x000, {0x01, 0x00}));
  EXPECT_EQ(co::encode_nmt({co::NmtCommand::kEnterPreOperational, 2}), frame(0x000, {0x80, 0x02}));
  EXPECT_EQ(co::encode_nmt({co::NmtCommand::kResetCommunication, 4}), frame(0x000, {0x82, 0x04}));
  for (auto c : {co::NmtCommand::kStart, co::NmtCommand::kStop, co::NmtCommand::kEnterPreOperational,
                 co::NmtCommand::kResetNode, co::NmtCommand::kResetCommunication}) {
    co::NmtMessage m{};
    ASSERT_EQ(co::decode_nmt(co::encode_nmt({c, 3}), m), DecodeStatus::kOk);
    EXPECT_EQ(m, (co::NmtMessage{c, 3}));
  }
  co::NmtMessage m{};
  EXPECT_EQ(co::decode_nmt(frame(0x000, {0x01}), m), DecodeStatus::kWrongLen);
  EXPECT_EQ(co::decode_nmt(frame(0x000, {0x03, 0x00}), m), DecodeStatus::kOutOfRange);
  EXPECT_EQ(co::decode_nmt(frame(0x000, {0x01, 0x80}), m), DecodeStatus::kOutOfRange);
  EXPECT_EQ(co::decode_nmt(frame(0x001, {0x01, 0x00}), m), DecodeStatus::kWrongId);
}

TEST(Nmt, SlaveStateMachine) {
  using S = co::NmtState;
  using C = co::NmtCommand;
  EXPECT_EQ(co::apply_nmt(S::kPreOperational, C::kStart), S::kOperational);
  EXPECT_EQ(co::apply_nmt(S::kOperational, C::kStop), S::kStopped);
  EXPECT_EQ(co::apply_nmt(S::kStopped, C::kEnterPreOperational), S::kPreOperational);
  EXPECT_EQ(co::apply_nmt(S::kOperational, C::kResetNode), S::kPreOperational);
}

TEST(Heartbeat, GoldenAndRejects) {
  EXPECT_EQ(co::encode_heartbeat({1, co::NmtState::kOperational}), frame(0x701, {0x05}));
  EXPECT_EQ(co::encode_heartbeat({4, co::NmtState::kPreOperational}), frame(0x704, {0x7F}));
  EXPECT_EQ(co::encode_heartbeat({127, co::NmtState::kBootUp}), frame(0x77F, {0x00}));
  co::Heartbeat h{};
  ASSERT_EQ(co::decode_heartbeat(frame(0x703, {0x04}), h), DecodeStatus::kOk);
  EXPECT_EQ(h, (co::Heartbeat{3, co::NmtState::kStopped}));
  EXPECT_EQ(co::decode_heartbeat(frame(0x703, {0x06}), h), DecodeStatus::kOutOfRange);
  EXPECT_EQ(co::decode_heartbeat(frame(0x703, {0x05, 0x00}), h), DecodeStatus::kWrongLen);
  EXPECT_EQ(co::decode_heartbeat(frame(0x183, {0x05}), h), DecodeStatus::kWrongId);
  CanFrame rtr = frame(0x703, {});
  rtr.rtr = true;
  EXPECT_EQ(co::decode_heartbeat(rtr, h), DecodeStatus::kRtr);
}

TEST(Sync, GoldenCounterAndWrap) {
  EXPECT_EQ(co::encode_sync({1}), frame(0x080, {0x01}));
  EXPECT_EQ(co::encode_sync({240}), frame(0x080, {0xF0}));
  EXPECT_EQ(co::encode_sync({0}), frame(0x080, {}));
  EXPECT_EQ(co::next_sync_counter(1), 2);
  EXPECT_EQ(co::next_sync_counter(240), 1);
  EXPECT_EQ(co::next_sync_counter(0), 1);
  co::Sync s{};
  ASSERT_EQ(co::decode_sync(frame(0x080, {0x2A}), s), DecodeStatus::kOk);
  EXPECT_EQ(s.counter, 42);
  EXPECT_EQ(co::decode_sync(frame(0x080, {0x00}), s), DecodeStatus::kOutOfRange);
  EXPECT_EQ(co::decode_sync(frame(0x080, {0xF1}), s), DecodeStatus::kOutOfRange);
  EXPECT_EQ(co::decode_sync(frame(0x080, {0x01, 0x02}), s), DecodeStatus::kWrongLen);
}

TEST(Sync, ProducerPeriodOnInjectedTime) {
  co::SyncProducer p{};
  auto a = p.poll(5'000'000);
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(*a, frame(0x080, {0x01}));
  EXPECT_FALSE(p.poll(5'999'999).has_value());
  auto b = p.poll(6'000'000);
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(b->data[0], 2);
  // A 3.5-period stall: one SYNC, no burst, schedule stays on the 1 ms grid.
  auto c = p.poll(9'500'000);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->data[0], 3);
  EXPECT_FALSE(p.poll(9'900'000).has_value());
  EXPECT_TRUE(p.poll(10'000'000).has_value());
}

TEST(Sync, PollIntoEqualsPollOverAnOldFrame) {
  co::SyncProducer a{};
  co::SyncProducer b{};
  // The buffer holds another classical frame (all 8 bytes, RTR): poll_into overwrites it.
  flexarm::hal::CanFrame f = frame(0x181, {1, 2, 3, 4, 5, 6, 7, 8});
  f.rtr = true;
  for (const std::uint64_t t : {5'000'000ULL, 5'999'999ULL, 6'000'000ULL, 9'500'000ULL, 10'000'000ULL}) {
    const auto want = a.poll(t);
    ASSERT_EQ(b.poll_into(t, f), want.has_value()) << t;
    if (want) {
      EXPECT_EQ(f, *want) << t;
    }
    EXPECT_EQ(b.next_ns, a.next_ns);
  }
}

TEST(Pdo, EncodeIntoEqualsEncodeOverAnOldFrame) {
  flexarm::hal::CanFrame f = frame(0x184, {9, 8, 7, 6, 5, 4, 3, 2});
  f.rtr = true;
  pdo::encode_into(f, 2, pdo::TorqueCommand{-1234});
  EXPECT_EQ(f, pdo::encode(2, pdo::TorqueCommand{-1234}));
  EXPECT_EQ(f, frame(0x202, {0x2E, 0xFB}));
  pdo::encode_into(f, 3, pdo::Control{0x000F});
  EXPECT_EQ(f, pdo::encode(3, pdo::Control{0x000F}));
}

TEST(Emcy, GoldenAndRoundTrip) {
  // RPDO timeout 0x8250 from drive 2, error register 0x11 (generic + communication).
  const co::Emcy e{2, 0x8250, 0x11, {0x01, 0x02, 0x03, 0x04, 0x05}};
  EXPECT_EQ(co::encode_emcy(e), frame(0x082, {0x50, 0x82, 0x11, 0x01, 0x02, 0x03, 0x04, 0x05}));
  co::Emcy d{};
  ASSERT_EQ(co::decode_emcy(co::encode_emcy(e), d), DecodeStatus::kOk);
  EXPECT_EQ(d, e);
  EXPECT_EQ(co::decode_emcy(frame(0x082, {0x50, 0x82}), d), DecodeStatus::kWrongLen);
  EXPECT_EQ(co::decode_emcy(frame(0x080, {0, 0, 0, 0, 0, 0, 0, 0}), d), DecodeStatus::kWrongId);
}

TEST(Pdo, TorqueCommandGolden) {
  // +0.1 Nm = 10000 per mille of 10 mNm = 0x2710 -> 10 27.
  const auto q = units::torque_to_permille(0.1);
  EXPECT_FALSE(q.saturated);
  EXPECT_EQ(pdo::encode(1, pdo::TorqueCommand{q.raw}), frame(0x201, {0x10, 0x27}));
  // -0.05 Nm = -5000 = 0xEC78 -> 78 EC.
  EXPECT_EQ(pdo::encode(3, pdo::TorqueCommand{units::torque_to_permille(-0.05).raw}), frame(0x203, {0x78, 0xEC}));
  pdo::TorqueCommand t{};
  ASSERT_EQ(pdo::decode(frame(0x202, {0xFF, 0x7F}), 2, t), DecodeStatus::kOk);
  EXPECT_EQ(t.target_torque_permille, 32767);
  EXPECT_DOUBLE_EQ(units::permille_to_torque_Nm(t.target_torque_permille), 0.32767);
  EXPECT_EQ(pdo::decode(frame(0x202, {0x00, 0x80}), 2, t), DecodeStatus::kOutOfRange);
  EXPECT_EQ(pdo::decode(frame(0x202, {0x00, 0x00, 0x00, 0x00}), 2, t), DecodeStatus::kWrongLen);
  EXPECT_EQ(pdo::decode(frame(0x201, {0x00, 0x00}), 2, t), DecodeStatus::kWrongId);
}

TEST(Pdo, TorqueSaturatesAndRejectsNaN) {
  auto q = units::torque_to_permille(0.5);
  EXPECT_TRUE(q.saturated);
  EXPECT_EQ(q.raw, 32767);
  q = units::torque_to_permille(-0.5);
  EXPECT_TRUE(q.saturated);
  EXPECT_EQ(q.raw, -32767);
  q = units::torque_to_permille(std::numeric_limits<double>::quiet_NaN());
  EXPECT_TRUE(q.saturated);
  EXPECT_EQ(q.raw, 0);
  q = units::torque_to_permille(0.32767);
  EXPECT_FALSE(q.saturated);
  EXPECT_EQ(q.raw, 32767);
}

TEST(Pdo, ControlAndStatusGolden) {
  EXPECT_EQ(pdo::encode(2, pdo::Control{0x000F}), frame(0x302, {0x0F, 0x00}));
  EXPECT_EQ(pdo::encode(2, pdo::Control{0x0180}), frame(0x302, {0x80, 0x01}));
  EXPECT_EQ(pdo::encode(1, pdo::Status{0x0237}), frame(0x281, {0x37, 0x02}));
  pdo::Status s{};
  ASSERT_EQ(pdo::decode(frame(0x281, {0x37, 0x02}), 1, s), DecodeStatus::kOk);
  EXPECT_EQ(s.statusword, 0x0237);
  pdo::Control c{};
  ASSERT_EQ(pdo::decode(frame(0x303, {0x06, 0x00}), 3, c), DecodeStatus::kOk);
  EXPECT_EQ(c.controlword, 0x0006);
}

TEST(Pdo, FeedbackGolden) {
  // Position: a quarter turn = 2^20 / 4 = 262144 counts = 0x00040000; velocity 1/4 rev/s =
  // 262144 counts/s = 262144 / 16 = 16384 LSB = 0x4000; torque -0.00001 Nm = -1 = 0xFFFF.
  const pdo::Feedback fb{262144, 16384, -1};
  EXPECT_EQ(pdo::encode(1, fb), frame(0x181, {0x00, 0x00, 0x04, 0x00, 0x00, 0x40, 0xFF, 0xFF}));
  pdo::Feedback d{};
  ASSERT_EQ(pdo::decode(frame(0x181, {0x00, 0x00, 0x04, 0x00, 0x00, 0x40, 0xFF, 0xFF}), 1, d), DecodeStatus::kOk);
  EXPECT_EQ(d, fb);
  EXPECT_NEAR(units::counts_to_rad(d.position_counts), 3.14159265358979 / 2.0, 1e-12);
  EXPECT_NEAR(units::velocity_lsb_to_rad_s(d.velocity_lsb), 3.14159265358979 / 2.0, 1e-12);
  // Velocity -1 LSB = -16 counts/s = FF FF.
  EXPECT_EQ(pdo::encode(2, pdo::Feedback{0, -1, 0}), frame(0x182, {0x00, 0x00, 0x00, 0x00, 0xFF, 0xFF, 0x00, 0x00}));
  EXPECT_NEAR(units::permille_to_torque_Nm(d.torque_permille), -1e-5, 1e-15);
  // Negative position -1 count = FF FF FF FF.
  EXPECT_EQ(pdo::encode(3, pdo::Feedback{-1, 0, 0}), frame(0x183, {0xFF, 0xFF, 0xFF, 0xFF, 0x00, 0x00, 0x00, 0x00}));
  EXPECT_EQ(pdo::decode(frame(0x181, {0, 0, 0, 0, 0x00, 0x80, 0, 0}), 1, d), DecodeStatus::kOutOfRange);
  EXPECT_EQ(pdo::decode(frame(0x181, {0, 0, 0, 0, 0, 0, 0}), 1, d), DecodeStatus::kWrongLen);
}

TEST(Pdo, DeflectionGolden) {
  // 1.5 mm = 1'500'000 nm = 0x0016E360 -> 60 E3 16 00.
  const auto q = units::m_to_deflection_lsb(1.5e-3);
  EXPECT_FALSE(q.saturated);
  EXPECT_EQ(pdo::encode(4, pdo::Deflection{q.raw}), frame(0x184, {0x60, 0xE3, 0x16, 0x00}));
  pdo::Deflection d{};
  // -2 um = -2000 = 0xFFFFF830 -> 30 F8 FF FF.
  ASSERT_EQ(pdo::decode(frame(0x184, {0x30, 0xF8, 0xFF, 0xFF}), 4, d), DecodeStatus::kOk);
  EXPECT_NEAR(units::deflection_lsb_to_m(d.deflection_lsb), -2e-6, 1e-18);
  EXPECT_EQ(pdo::decode(frame(0x184, {0x30, 0xF8, 0xFF}), 4, d), DecodeStatus::kWrongLen);
}

TEST(Pdo, DeflectionSensorFaultValue) {
  // A NaN or infinite deflection is no reading: INT32 min (00 00 00 80), never 0 m.
  for (const double x : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity()}) {
    const auto q = units::m_to_deflection_lsb(x);
    EXPECT_EQ(q.raw, units::kInt32Invalid) << x;
    EXPECT_TRUE(q.saturated);
  }
  EXPECT_EQ(units::m_to_deflection_lsb(-3.0).raw, -2147483647);  // saturation stays off the reserved value
  EXPECT_EQ(pdo::encode(4, pdo::Deflection{units::kInt32Invalid}), frame(0x184, {0x00, 0x00, 0x00, 0x80}));
  pdo::Deflection d{};
  EXPECT_EQ(pdo::decode(frame(0x184, {0x00, 0x00, 0x00, 0x80}), 4, d), DecodeStatus::kOutOfRange);
  // The master's gauge: flagged, not usable, no sample taken.
  co::CanopenStrainGauge g;
  flexarm::hal::monitor::SyncWindow always{};
  always.on_sync(1, 0);  // both frames below are inside its window
  ASSERT_TRUE(g.on_frame({frame(0x184, {0x10, 0, 0, 0}), 1000}, always));
  EXPECT_FALSE(g.evaluate(1000).sensor_fault);
  ASSERT_TRUE(g.on_frame({frame(0x184, {0x00, 0x00, 0x00, 0x80}), 2000}, always));
  const auto st = g.evaluate(2000);
  EXPECT_TRUE(st.sensor_fault);
  EXPECT_FALSE(st.usable);
  EXPECT_EQ(st.deflection_lsb, 0x10);  // the last valid reading is kept, not replaced
  EXPECT_EQ(g.sensor_faults(), 1u);
  EXPECT_EQ(g.sample_count(), 1u);
}

TEST(Pdo, RoundTripSweep) {
  for (int v = -32767; v <= 32767; v += 97) {
    const auto s16 = static_cast<std::int16_t>(v);
    pdo::TorqueCommand t{};
    ASSERT_EQ(pdo::decode(pdo::encode(2, pdo::TorqueCommand{s16}), 2, t), DecodeStatus::kOk);
    EXPECT_EQ(t.target_torque_permille, s16);
    const pdo::Feedback fb{v * 65537, s16, static_cast<std::int16_t>(-v)};
    pdo::Feedback d{};
    ASSERT_EQ(pdo::decode(pdo::encode(2, fb), 2, d), DecodeStatus::kOk);
    EXPECT_EQ(d, fb);
    pdo::Deflection g{};
    ASSERT_EQ(pdo::decode(pdo::encode(4, pdo::Deflection{v * 65537}), 4, g), DecodeStatus::kOk);
    EXPECT_EQ(g.deflection_lsb, v * 65537);
  }
}

TEST(Units, ScalingConstants) {
  EXPECT_EQ(units::kRatedTorque_mNm, 10u);
  EXPECT_DOUBLE_EQ(units::kTorqueNmPerLsb, 1e-5);
  EXPECT_EQ(units::kEncoderCountsPerRev, 1048576u);  // 2^20
  EXPECT_EQ(units::kVelocityCountsPerSecPerLsb, 16u);
  EXPECT_NEAR(units::kRadPerCount, 5.992112452678286e-06, 1e-20);      // 2 pi / 2^20
  EXPECT_NEAR(units::kRadPerSecPerLsb, 9.587379924285257e-05, 1e-19);  // 16 * 2 pi / 2^20
  const auto c = units::rad_to_counts(1.0);
  EXPECT_EQ(c.raw, 166886);  // 2^20 / (2 pi) = 166886.054
  const auto v = units::rad_s_to_velocity_lsb(3.0);
  EXPECT_FALSE(v.saturated);  // the 3 rad/s joint speed limit is encodable
  EXPECT_EQ(v.raw, 31291);    // 3 / 9.58738e-5 = 31291.135
  const auto top = units::rad_s_to_velocity_lsb(3.1415);
  EXPECT_FALSE(top.saturated);  // 3.1415 / 9.58738e-5 = 32767.03: rounds to the range end
  EXPECT_EQ(top.raw, 32767);    // 32767 LSB = 3.14150 rad/s
  const auto over = units::rad_s_to_velocity_lsb(3.2);
  EXPECT_TRUE(over.saturated);  // 33377.1 LSB: beyond the range
  EXPECT_EQ(over.raw, 32767);
  const auto under = units::rad_s_to_velocity_lsb(-3.2);
  EXPECT_TRUE(under.saturated);
  EXPECT_EQ(under.raw, -32767);
}
