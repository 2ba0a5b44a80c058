// fx::Fixed: rounding, saturation and the sticky status, exact products and mixed sums,
// comparisons across formats, quotients (and their zero divisor), sincos's error bound,
// constant evaluation, and Eigen products of mixed formats.
#include "flexarm/fw/fixed.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <type_traits>

#include "flexarm/fw/fixed_convert.hpp"
#include "flexarm/fw/fixed_eigen.hpp"

namespace fx = flexarm::fx;
using Q2 = fx::Fixed<std::int32_t, -2>;  // LSB 0.25
using Q4 = fx::Fixed<std::int32_t, -4>;
using Q8 = fx::Fixed<std::int32_t, -8>;
using Q20 = fx::Fixed<std::int32_t, -20>;
using Q30 = fx::Fixed<std::int32_t, -30>;

namespace {
struct FixedTest : ::testing::Test {
  void SetUp() override { fx::clear_status(); }
};
}  // namespace

TEST_F(FixedTest, LiteralsRoundToNearestTiesAway) {
  EXPECT_EQ(Q2(0.125).raw(), 1);  // half an LSB: away from zero
  EXPECT_EQ(Q2(-0.125).raw(), -1);
  EXPECT_EQ(Q2(0.124).raw(), 0);
  EXPECT_EQ(Q2(0.375).raw(), 2);  // 1.5 LSB -> 2
  EXPECT_EQ(Q2(-0.375).raw(), -2);
  static_assert(Q30(1.0).raw() == (1 << 30));
  static_assert(Q20(-3.5).raw() == -3670016);
}

TEST_F(FixedTest, ConversionRoundsTiesAwayAndSaturatesWithFlag) {
  EXPECT_EQ(Q4(Q8::from_raw(8)).raw(), 1);  // 0.5 LSB of Q4
  EXPECT_EQ(Q4(Q8::from_raw(-8)).raw(), -1);
  EXPECT_EQ(Q4(Q8::from_raw(7)).raw(), 0);
  EXPECT_EQ(Q4(Q8::from_raw(-24)).raw(), -2);  // -1.5 -> -2
  EXPECT_FALSE(fx::status().overflow);
  const Q30 s = Q30(Q20(3.0));  // Q1.30 holds |x| < 2
  EXPECT_EQ(s.raw(), Q30::kRawMax);
  EXPECT_TRUE(fx::status().overflow);
  fx::clear_status();
  EXPECT_EQ(Q30(Q20(-3.0)).raw(), -Q30::kRawMax);  // symmetric range
  EXPECT_TRUE(fx::status().overflow);
}

TEST_F(FixedTest, SameFormatSumSaturatesInThirtyTwoBits) {
  const auto s = Q30::max() + Q30::max();
  static_assert(std::is_same_v<decltype(s), const Q30>);
  EXPECT_EQ(s.raw(), Q30::kRawMax);
  EXPECT_TRUE(fx::status().overflow);
  fx::clear_status();
  EXPECT_EQ((-Q30::max()).raw(), -Q30::kRawMax);  // negation never overflows
  EXPECT_FALSE(fx::status().overflow);
  EXPECT_EQ((Q30(0.5) - Q30(0.75)).raw(), -(1 << 28));
}

TEST_F(FixedTest, ProductsAreExactSixtyFourBitIntermediates) {
  const auto p = Q20(1.5) * Q30(-0.25);
  static_assert(std::is_same_v<decltype(p), const fx::Fixed<std::int64_t, -50>>);
  EXPECT_EQ(p.raw(), -(std::int64_t{3} << 47));
  // Largest int32 magnitudes: exact, no flag.
  const auto big = Q30::max() * Q30::max();
  EXPECT_EQ(big.raw(), Q30::kRawMax * Q30::kRawMax);
  EXPECT_FALSE(fx::status().overflow);
}

TEST_F(FixedTest, MixedSumsAlignToTheFinerExponent) {
  const auto s = Q20(1.0) + Q30(0.25);
  static_assert(std::is_same_v<decltype(s), const fx::Fixed<std::int64_t, -30>>);
  EXPECT_EQ(s.raw(), (std::int64_t{5} << 28));
  EXPECT_EQ(Q20(s).raw(), (5 << 18));
}

TEST_F(FixedTest, ComparisonsAreExactAcrossFormats) {
  EXPECT_TRUE(Q20(0.5) == Q30(0.5));
  EXPECT_TRUE(Q30::from_raw(1) > Q20(0.0));
  EXPECT_TRUE(Q30::from_raw(1) < Q20::from_raw(1));
  EXPECT_TRUE(Q2(-1.0) < Q30(-0.75));
  EXPECT_FALSE(fx::status().overflow);
}

TEST_F(FixedTest, QuotientRoundsAndDefinesZeroDivisor) {
  EXPECT_EQ(fx::quotient<Q20>(Q30(1.0), Q20(3.0)).raw(), 349525);  // 2^20 / 3 = 349525.33
  EXPECT_EQ(fx::quotient<Q20>(Q30(-1.0), Q20(3.0)).raw(), -349525);
  EXPECT_EQ(fx::quotient<Q2>(Q2(0.25), Q2(2.0)).raw(), 1);  // 0.125 -> tie, away
  EXPECT_EQ(fx::quotient<Q2>(Q2(-0.25), Q2(2.0)).raw(), -1);
  EXPECT_FALSE(fx::status().overflow);
  EXPECT_EQ(fx::quotient<Q20>(Q30(0.5), Q20(0.0)).raw(), Q20::kRawMax);
  EXPECT_TRUE(fx::status().div_by_zero);
  EXPECT_TRUE(fx::status().overflow);
  fx::clear_status();
  EXPECT_EQ(fx::quotient<Q20>(Q30(-0.5), Q20(0.0)).raw(), -Q20::kRawMax);
  EXPECT_EQ(fx::quotient<Q20>(Q30(0.0), Q20(0.0)).raw(), 0);
  fx::clear_status();
  // A result beyond the format saturates and flags.
  EXPECT_EQ(fx::quotient<Q30>(Q20(1.0), Q20(0.25)).raw(), Q30::kRawMax);
  EXPECT_TRUE(fx::status().overflow);
}

TEST_F(FixedTest, QuotientErrorIsAtMostHalfAnLsb) {
  double worst = 0.0;
  for (int a = -3000; a <= 3000; a += 7) {
    for (int b = 1; b < 2000; b += 13) {
      const auto na = Q20::from_raw(std::int64_t{a} * 977);
      const auto nb = Q30::from_raw(std::int64_t{b} * 65537);
      const Q20 q = fx::quotient<Q20>(na, nb);
      const double exact = fx::to_double(na) / fx::to_double(nb);
      if (std::fabs(exact) < 2000.0)
        worst = std::fmax(worst, std::fabs(fx::to_double(q) - exact) / std::ldexp(1.0, -20));
    }
  }
  EXPECT_LE(worst, 0.5 + 1e-9);
}

// The stated bound of docs/fixed-point.md: |error| <= 1 LSB of Q1.30 (9.3e-10) for every
// angle of a Q-29 format (|angle| < 4 rad); measured 0.98 LSB (every 1999th raw value).
TEST_F(FixedTest, SinCosErrorBound) {
  using A = fx::Fixed<std::int32_t, -29>;
  double worst = 0.0;
  for (std::int64_t r = -A::kRawMax; r <= A::kRawMax; r += 1999) {
    const A a = A::from_raw(r);
    fx::Trig s;
    fx::Trig c;
    fx::sincos(a, s, c);
    const double x = fx::to_double(a);
    worst = std::fmax(worst, std::fabs(fx::to_double(s) - std::sin(x)));
    worst = std::fmax(worst, std::fabs(fx::to_double(c) - std::cos(x)));
  }
  // Minimax sincos (fixed.hpp): measured 0.98 LSB over this sweep (the Taylor form it
  // replaced: 1.46 LSB, bound 2 LSB); docs/fixed-point.md.
  EXPECT_LE(worst, 1.0 * std::ldexp(1.0, -30)) << "max error " << worst;
  EXPECT_FALSE(fx::status().overflow);
  // Exact points.
  fx::Trig s;
  fx::Trig c;
  fx::sincos(A(0.0), s, c);
  EXPECT_EQ(s.raw(), 0);
  EXPECT_EQ(c.raw(), 1 << 30);
}

TEST_F(FixedTest, ConstantEvaluation) {
  constexpr auto v = Q20(Q20(1.5) * Q20(2.0) + Q20(0.25));
  static_assert(v.raw() == Q20(3.25).raw());
  constexpr auto q = fx::quotient<Q20>(Q20(1.0), Q20(4.0));
  static_assert(q.raw() == Q20(0.25).raw());
  SUCCEED();
}

TEST_F(FixedTest, FromDoubleRoundsSaturatesAndFlagsNan) {
  EXPECT_EQ(fx::from_double<Q2>(0.125).raw(), 1);
  EXPECT_EQ(fx::from_double<Q2>(-0.125).raw(), -1);
  EXPECT_FALSE(fx::status().overflow);
  EXPECT_EQ(fx::from_double<Q30>(5.0).raw(), Q30::kRawMax);
  EXPECT_TRUE(fx::status().overflow);
  fx::clear_status();
  EXPECT_EQ(fx::from_double<Q30>(std::nan("")).raw(), 0);
  EXPECT_TRUE(fx::status().overflow);
  EXPECT_TRUE(fx::representable<Q30>(1.9));
  EXPECT_FALSE(fx::representable<Q30>(2.1));
}

TEST_F(FixedTest, EigenMixedFormatProducts) {
  Eigen::Matrix<Q20, 2, 2> m;
  m << Q20(1.0), Q20(2.0), Q20(-0.5), Q20(0.25);
  Eigen::Matrix<Q30, 2, 1> v(Q30(0.5), Q30(-0.25));
  const Eigen::Matrix<Q20, 2, 1> r = (m * v).template cast<Q20>();
  EXPECT_EQ(r(0).raw(), Q20(0.0).raw());      // 1*0.5 + 2*(-0.25)
  EXPECT_EQ(r(1).raw(), Q20(-0.3125).raw());  // -0.25 - 0.0625
  const auto d = m.row(0).dot(v.transpose());
  static_assert(std::is_same_v<decltype(d), const fx::Fixed<std::int64_t, -50>>);
  EXPECT_EQ(d.raw(), 0);
  const Eigen::Matrix<Q20, 2, 1> s = (m.col(0) + v).template cast<Q20>();
  EXPECT_EQ(s(0).raw(), Q20(1.5).raw());
}
