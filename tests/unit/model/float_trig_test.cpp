// fw::math::sin/cos(float) (float_trig.hpp): accuracy against double, and the bits that the
// Cortex-M4F computes too (the board image replays the HIL trace bit for bit with them).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "flexarm/fw/quantity.hpp"
#include "flexarm/fw/types.hpp"

namespace fw = flexarm::fw;

namespace {
double ulps(float got, double want) {
  if (want == 0.0) return std::fabs(static_cast<double>(got)) / std::ldexp(1.0, -149);
  return std::fabs(static_cast<double>(got) - want) / std::ldexp(1.0, std::ilogb(want) - 23);
}
}  // namespace

TEST(FloatTrig, WithinTwoUlpOnTenRadiansEitherSide) {
  double worst_s = 0.0;
  double worst_c = 0.0;
  for (int i = -2'000'000; i <= 2'000'000; ++i) {
    const float x = static_cast<float>(i) * 5e-6f;
    const double xd = static_cast<double>(x);
    if (std::sin(xd) != 0.0) worst_s = std::max(worst_s, ulps(fw::math::sin(x), std::sin(xd)));
    worst_c = std::max(worst_c, ulps(fw::math::cos(x), std::cos(xd)));
  }
  EXPECT_LT(worst_s, 2.0);
  EXPECT_LT(worst_c, 2.0);
}

TEST(FloatTrig, OverloadIsWhatTheModelCalls) {
  // model.hpp calls math::sin/cos on Angle_rad<float>: the float overloads, not std::sinf.
  static_assert(std::is_same_v<fw::Angle_rad<float>, float>);
  const fw::Angle_rad<float> th(0.3f);
  const float a = fw::math::sin(th);
  const float b = fw::math::sin(0.3f);
  EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0);
}

TEST(FloatTrig, ExactValues) {
  EXPECT_EQ(fw::math::sin(0.0f), 0.0f);
  EXPECT_EQ(fw::math::cos(0.0f), 1.0f);
  EXPECT_EQ(fw::math::sin(-0.5f), -fw::math::sin(0.5f));
  EXPECT_EQ(fw::math::cos(-0.5f), fw::math::cos(0.5f));
}
