// Transport model: "ideal" passes the command through; "delayed-quantised" delays it by one control
// period and quantises it to the torque step.
#include <gtest/gtest.h>

#include <string>

#include "flexarm/sim/config.hpp"
#include "flexarm/sim/transport.hpp"

namespace flexarm::sim {
namespace {

TEST(Transport, QuantiseToStep) {
  EXPECT_DOUBLE_EQ(quantise_torque(0.00012345, 1e-4), 1e-4);
  EXPECT_DOUBLE_EQ(quantise_torque(0.00016, 1e-4), 2e-4);
  EXPECT_DOUBLE_EQ(quantise_torque(-0.00016, 1e-4), -2e-4);
  EXPECT_DOUBLE_EQ(quantise_torque(0.00004, 1e-4), 0.0);
  EXPECT_DOUBLE_EQ(quantise_torque(1.23456, 1e-3), 1.235);
  EXPECT_EQ(quantise_torque(0.123456789, 0.0), 0.123456789);  // step 0: unchanged
}

TEST(Transport, IdealIsIdentity) {
  Transport t(TransportConfig{TransportKind::kIdeal, 1e-4});
  const Joint3 a{0.123456789, -1.0, 2e-7};
  EXPECT_EQ(t.apply(a), a);
  EXPECT_EQ(t.apply(a), a);
}

TEST(Transport, DelayedQuantisedDelaysOnePeriodAndQuantises) {
  Transport t(TransportConfig{TransportKind::kDelayedQuantised, 1e-4});
  const Joint3 a{0.01234, -0.02346, 0.0};
  const Joint3 b{0.5, 0.25, -0.125};
  EXPECT_EQ(t.apply(a), (Joint3{0.0, 0.0, 0.0}));  // nothing has arrived yet
  const Joint3 ra = t.apply(b);
  EXPECT_DOUBLE_EQ(ra[0], 0.0123);
  EXPECT_DOUBLE_EQ(ra[1], -0.0235);
  EXPECT_DOUBLE_EQ(ra[2], 0.0);
  const Joint3 rb = t.apply(b);
  EXPECT_DOUBLE_EQ(rb[0], 0.5);
  EXPECT_DOUBLE_EQ(rb[1], 0.25);
  EXPECT_DOUBLE_EQ(rb[2], -0.125);
}

TEST(Transport, Names) {
  EXPECT_EQ(parse_transport("delayed-quantised"), TransportKind::kDelayedQuantised);
  EXPECT_EQ(parse_transport("ideal"), TransportKind::kIdeal);
  EXPECT_EQ(parse_transport("canopen"), TransportKind::kCanopen);
  EXPECT_EQ(transport_name(TransportKind::kDelayedQuantised), "delayed-quantised");
}

TEST(Transport, OldNameCanIsRefusedNamingTheNewOne) {
  try {
    (void)parse_transport("can");
    FAIL() << "'can' accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("renamed 'delayed-quantised'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace flexarm::sim
