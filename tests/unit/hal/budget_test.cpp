// Bus budget of one 1 kHz control cycle at 1 Mbit/s (docs/can-protocol.md "Bus budget").
#include <gtest/gtest.h>

#include <cstdio>

#include "flexarm/hal/bus_budget.hpp"

namespace budget = flexarm::hal::budget;

TEST(BusBudget, FrameLengthFormula) {
  EXPECT_EQ(budget::worst_bits(0), 55u);   // can-utils canframelen.c, worst case
  EXPECT_EQ(budget::worst_bits(8), 135u);  // 135 us at 1 Mbit/s
  EXPECT_EQ(budget::best_bits(8), 111u);
  EXPECT_EQ(budget::bits_per_cycle(), 1000u);
}

TEST(BusBudget, CyclicWorstCaseFitsIn80Percent) {
  // Hand sum: SYNC(1 B) 65 + 3 x RPDO1(2 B) 75 + 3 x TPDO1(8 B) 135 + gauge(4 B) 95.
  const std::uint32_t hand = 65 + 3 * 75 + 3 * 135 + 95;
  EXPECT_EQ(hand, 790u);
  EXPECT_EQ(budget::cyclic_worst_bits(), hand);
  const double load = static_cast<double>(budget::cyclic_worst_bits()) / static_cast<double>(budget::bits_per_cycle());
  std::printf("cyclic worst case %u bits/cycle = %.1f %%; no stuffing %u bits = %.1f %%\n", budget::cyclic_worst_bits(),
              100.0 * load, budget::cyclic_best_bits(), 100.0 * budget::cyclic_best_bits() / budget::bits_per_cycle());
  EXPECT_LE(load, budget::kMaxCyclicLoad);
  // The naive layout (4-byte command with controlword in the cyclic RPDO) would not fit.
  EXPECT_GT(65 + 3 * budget::worst_bits(4) + 3 * 135 + 95, 800u);
}

TEST(BusBudget, SporadicTrafficAccounted) {
  // 5 heartbeats (1 B, 65 bits) per 100 ms = 3.25 bits per 1 ms cycle.
  EXPECT_DOUBLE_EQ(budget::heartbeat_bits_per_cycle(), 3.25);
  // Statusword TPDO2 at its inhibit time (10 ms), all 3 drives: 22.5 bits per cycle.
  EXPECT_DOUBLE_EQ(budget::status_worst_bits_per_cycle(), 22.5);
  const double sustained =
      (budget::cyclic_worst_bits() + budget::heartbeat_bits_per_cycle()) / budget::bits_per_cycle();
  std::printf("cyclic + heartbeats %.2f %%; + statusword storm %.2f %%\n", 100.0 * sustained,
              100.0 * (sustained + budget::status_worst_bits_per_cycle() / budget::bits_per_cycle()));
  EXPECT_LE(sustained, 0.80);
}
