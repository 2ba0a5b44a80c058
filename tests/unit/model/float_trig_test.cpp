// fw::math::sin/cos(float) (float_trig.hpp): accuracy against double, and the bits that the
// Cortex-M4F computes too (the board image replays the HIL trace bit for bit with them).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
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
  EXPECT_EQ(std::bit_cast<std::uint32_t>(a), std::bit_cast<std::uint32_t>(b));
}

TEST(FloatTrig, ExactValues) {
  EXPECT_EQ(fw::math::sin(0.0f), 0.0f);
  EXPECT_EQ(fw::math::cos(0.0f), 1.0f);
  EXPECT_EQ(fw::math::sin(-0.5f), -fw::math::sin(0.5f));
  EXPECT_EQ(fw::math::cos(-0.5f), fw::math::cos(0.5f));
}

TEST(FloatTrig, SincosIsBitwiseSinAndCos) {
  // model.hpp's dir() calls math::sincos: it must give exactly math::sin and math::cos
  // (the board replay and the host results depend on those bits). Every float step of
  // 1/1024 rad on [-10, 10] plus the octant boundaries and signed zeros.
  int mismatches = 0;
  auto check = [&mismatches](float x) {
    float s = 1.0f;
    float c = 1.0f;
    fw::math::sincos(x, s, c);
    const float s_ref = fw::math::sin(x);
    const float c_ref = fw::math::cos(x);
    if (std::bit_cast<std::uint32_t>(s) != std::bit_cast<std::uint32_t>(s_ref) ||
        std::bit_cast<std::uint32_t>(c) != std::bit_cast<std::uint32_t>(c_ref))
      ++mismatches;
  };
  for (int k = -10240; k <= 10240; ++k) check(static_cast<float>(k) / 1024.0f);
  for (int k = -12; k <= 12; ++k) {
    const float b = static_cast<float>(k) * 0.785398163f;  // near k pi/4
    check(std::nextafter(b, -100.0f));
    check(b);
    check(std::nextafter(b, 100.0f));
  }
  check(-0.0f);
  EXPECT_EQ(mismatches, 0);
}
