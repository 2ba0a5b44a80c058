// fx::Fixed's primitives and operators, written for short Cortex-M3 code (fixed.hpp),
// against the straightforward forms they replaced (magnitude, shift, sign; sums and
// negation through a saturating int64 from_raw): bit for bit and flag for flag, over the
// edge values of every operand range and a fixed pseudo-random sample. Also: the default
// constructor leaves a Fixed trivial like a float, value-initialisation gives 0.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <vector>

#include "flexarm/fw/fixed.hpp"
#include "flexarm/fw/fixed_eigen.hpp"

namespace fx = flexarm::fx;

namespace {
constexpr std::int64_t kMax64 = std::numeric_limits<std::int64_t>::max();
constexpr std::int64_t kMin64 = std::numeric_limits<std::int64_t>::min();

// --- the reference forms (fixed.hpp before the Cortex-M3 rewrite) ------------------------
std::uint64_t ref_magnitude(std::int64_t v) {
  return v < 0 ? static_cast<std::uint64_t>(-(v + 1)) + 1U : static_cast<std::uint64_t>(v);
}
std::int64_t ref_with_sign(std::uint64_t mag, bool negative) {
  return negative ? -static_cast<std::int64_t>(mag) : static_cast<std::int64_t>(mag);
}
template <class Rep> std::int64_t ref_saturate(std::int64_t v, bool& flag) {
  constexpr auto kMax = static_cast<std::int64_t>(std::numeric_limits<Rep>::max());
  if (v > kMax) {
    flag = true;
    return kMax;
  }
  if (v < -kMax) {
    flag = true;
    return -kMax;
  }
  return v;
}
std::int64_t ref_shift_right_round(std::int64_t v, int k) {
  if (k == 0) return v;
  if (k > 63) return 0;
  const std::uint64_t mag = ref_magnitude(v);
  const std::uint64_t half = std::uint64_t{1} << (k - 1);
  const std::uint64_t r = (mag >> k) + (((mag & ((half << 1) - 1U)) >= half) ? 1U : 0U);
  return ref_with_sign(r, v < 0);
}
std::int64_t ref_shift_left_sat(std::int64_t v, int k, bool& flag) {
  if (v == 0 || k == 0) return v;
  if (k >= 63 || ref_magnitude(v) > static_cast<std::uint64_t>(kMax64 >> k)) {
    flag = true;
    return v < 0 ? -kMax64 : kMax64;
  }
  return v * (std::int64_t{1} << k);
}
std::int64_t ref_add_sat(std::int64_t a, std::int64_t b, bool& flag) {
  std::int64_t r = 0;
  if (__builtin_add_overflow(a, b, &r) || r == kMin64) {
    flag = true;
    return a < 0 ? -kMax64 : kMax64;
  }
  return r;
}
std::int64_t ref_rescale(std::int64_t v, int k, bool& flag) {
  return k >= 0 ? ref_shift_left_sat(v, k, flag) : ref_shift_right_round(v, -k);
}

// --- operands ------------------------------------------------------------------------
std::uint64_t next(std::uint64_t& s) {  // splitmix64, fixed seed: the same sample every run
  s += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = s;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
/// Edge values (0, +-1, +-2^j +- 1, the int32 and int64 limits) and random values of
/// every magnitude, inside [-bound, bound].
std::vector<std::int64_t> operands(std::int64_t bound) {
  std::vector<std::int64_t> v{0, 1, -1, bound, -bound, bound - 1, -bound + 1};
  for (int j = 1; j < 63; ++j) {
    const std::int64_t p = std::int64_t{1} << j;
    for (const std::int64_t x : {p, p - 1, p + 1, p / 2 * 3, -p, -p + 1, -p - 1, -(p / 2 * 3)}) {
      if (x <= bound && x >= -bound) v.push_back(x);
    }
  }
  std::uint64_t s = 12345;
  for (int i = 0; i < 4000; ++i) {
    const int bits = static_cast<int>(next(s) % 64U);
    auto x = static_cast<std::int64_t>(next(s) >> (64 - (bits == 0 ? 1 : bits)));
    if (x > bound) x = bound;
    v.push_back((next(s) & 1U) != 0U ? x : -x);
  }
  return v;
}

struct FixedReferenceTest : ::testing::Test {
  void SetUp() override { fx::clear_status(); }
};

/// Runs f (the implementation) and checks its value and overflow flag against ref.
template <class F, class G> void expect_same(F f, G ref, const char* what, std::int64_t v, int k) {
  fx::clear_status();
  const std::int64_t got = f();
  const bool got_flag = fx::status().overflow;
  bool ref_flag = false;
  const std::int64_t want = ref(ref_flag);
  ASSERT_EQ(got, want) << what << " v=" << v << " k=" << k;
  ASSERT_EQ(got_flag, ref_flag) << what << " flag, v=" << v << " k=" << k;
}
}  // namespace

TEST_F(FixedReferenceTest, ShiftRightRoundMatchesTheMagnitudeForm) {
  for (const std::int64_t v : operands(kMax64)) {
    for (int k = 0; k <= 70; ++k) {
      expect_same([&] { return fx::detail::shift_right_round(v, k); },
                  [&](bool&) { return ref_shift_right_round(v, k); }, "shift_right_round", v, k);
    }
  }
}

TEST_F(FixedReferenceTest, ShiftLeftRescaleSaturateAndAddMatch) {
  const auto ops = operands(kMax64);
  for (const std::int64_t v : ops) {
    for (int k = 0; k <= 66; ++k) {
      expect_same([&] { return fx::detail::shift_left_sat(v, k); },
                  [&](bool& f) { return ref_shift_left_sat(v, k, f); }, "shift_left_sat", v, k);
      expect_same([&] { return fx::detail::rescale(v, k); }, [&](bool& f) { return ref_rescale(v, k, f); }, "rescale",
                  v, k);
      expect_same([&] { return fx::detail::rescale(v, -k); }, [&](bool& f) { return ref_rescale(v, -k, f); }, "rescale",
                  v, -k);
    }
    expect_same([&] { return fx::detail::saturate<std::int32_t>(v); },
                [&](bool& f) { return ref_saturate<std::int32_t>(v, f); }, "saturate<int32>", v, 0);
    expect_same([&] { return fx::detail::saturate<std::int64_t>(v); },
                [&](bool& f) { return ref_saturate<std::int64_t>(v, f); }, "saturate<int64>", v, 0);
  }
  expect_same([&] { return fx::detail::saturate<std::int64_t>(kMin64); },
              [&](bool& f) { return ref_saturate<std::int64_t>(kMin64, f); }, "saturate<int64>", kMin64, 0);
  for (std::size_t i = 0; i + 1 < ops.size(); i += 3) {
    const std::int64_t a = ops[i];
    const std::int64_t b = ops[ops.size() - 1 - i];
    expect_same([&] { return fx::detail::add_sat(a, b); }, [&](bool& f) { return ref_add_sat(a, b, f); }, "add_sat", a,
                static_cast<int>(i));
  }
  // add_sat's fast test reads the high words only: every pair of edge values (overflow
  // both ways, a sum of INT64_MIN from either operand's sign, high words of INT32_MIN with
  // a nonzero low word), each against the builtin form.
  const std::vector<std::int64_t> edges{0,
                                        1,
                                        -1,
                                        2,
                                        -2,
                                        kMax64,
                                        -kMax64,
                                        kMin64,
                                        kMax64 - 1,
                                        kMin64 + 2,
                                        kMin64 + 5,
                                        kMin64 + (std::int64_t{1} << 31),
                                        std::int64_t{1} << 62,
                                        -(std::int64_t{1} << 62),
                                        std::int64_t{1} << 32,
                                        -(std::int64_t{1} << 32),
                                        (std::int64_t{1} << 32) - 1,
                                        -((std::int64_t{1} << 32) - 1),
                                        std::int64_t{0xFFFFFFFF} << 31};
  for (const std::int64_t a : edges) {
    for (const std::int64_t b : edges) {
      expect_same([&] { return fx::detail::add_sat(a, b); }, [&](bool& f) { return ref_add_sat(a, b, f); }, "add_sat",
                  a, static_cast<int>(b >> 32));
    }
  }
}

namespace {
/// Conversion Fixed<To>(Fixed<From>) against ref_saturate(ref_rescale(raw)).
template <class From, class To> void check_conversion() {
  for (const std::int64_t raw : operands(From::kRawMax)) {
    const From x = From::from_raw(raw);
    expect_same([&] { return static_cast<std::int64_t>(To(x).raw()); },
                [&](bool& f) {
                  const std::int64_t r = ref_rescale(raw, From::kExponent - To::kExponent, f);
                  return ref_saturate<typename To::rep_type>(r, f);
                },
                "conversion", raw, From::kExponent - To::kExponent);
  }
}
template <int E> using F32 = fx::Fixed<std::int32_t, E>;
template <int E> using F64 = fx::Fixed<std::int64_t, E>;
}  // namespace

TEST_F(FixedReferenceTest, ConversionsMatchRescaleThenSaturate) {
  check_conversion<F32<-30>, F32<-29>>();  // 32 -> 32, right by 1
  check_conversion<F32<-30>, F32<-20>>();
  check_conversion<F32<-30>, F32<0>>();    // right by 30
  check_conversion<F32<-40>, F32<-8>>();   // right by 32: the 64-bit path
  check_conversion<F32<-20>, F32<-30>>();  // left, saturating
  check_conversion<F32<-29>, F32<-60>>();  // left by 31
  check_conversion<F64<-63>, F32<-33>>();  // int64 products to int32
  check_conversion<F64<-58>, F32<-30>>();
  check_conversion<F64<-31>, F32<-30>>();  // int64 to int32, right by 1..31: the branch-free
  check_conversion<F64<-40>, F32<-20>>();  // case for |raw| < 2^(30 + k), the general one beyond
  check_conversion<F64<-47>, F32<-30>>();
  check_conversion<F64<-61>, F32<-30>>();  // right by 31
  check_conversion<F64<-62>, F32<-30>>();  // right by 32: the general form
  check_conversion<F64<-40>, F32<-45>>();  // int64 left
  check_conversion<F64<-30>, F64<-60>>();  // int64 to int64
  check_conversion<F64<-60>, F64<-2>>();
}

namespace {
/// Sums, differences, negation and comparison of a and b against the reference forms:
/// the same int32 format saturates the exact int64 sum to int32; mixed formats align
/// (saturating) and add (saturating) in int64.
template <class A, class B> void check_sums() {
  constexpr int kE = A::kExponent < B::kExponent ? A::kExponent : B::kExponent;
  constexpr bool kSame32 = A::kExponent == B::kExponent && std::is_same_v<typename A::rep_type, std::int32_t> &&
                           std::is_same_v<typename B::rep_type, std::int32_t>;
  const auto as = operands(A::kRawMax);
  const auto bs = operands(B::kRawMax);
  for (std::size_t i = 0; i < as.size(); i += 2) {
    const A a = A::from_raw(as[i]);
    for (std::size_t j = (i * 7) % 5; j < bs.size(); j += 97) {
      const B b = B::from_raw(bs[j]);
      const auto ref_sum = [&](std::int64_t x, std::int64_t y, bool& f) {
        if constexpr (kSame32) return ref_saturate<std::int32_t>(x + y, f);
        const std::int64_t xa = ref_shift_left_sat(x, A::kExponent - kE, f);
        const std::int64_t ya = ref_shift_left_sat(y, B::kExponent - kE, f);
        return ref_saturate<std::int64_t>(ref_add_sat(xa, ya, f), f);
      };
      expect_same([&] { return static_cast<std::int64_t>((a + b).raw()); },
                  [&](bool& f) { return ref_sum(a.raw(), b.raw(), f); }, "a + b", a.raw(), 0);
      expect_same(
          [&] { return static_cast<std::int64_t>((a - b).raw()); },
          [&](bool& f) { return ref_sum(a.raw(), ref_saturate<typename B::rep_type>(-std::int64_t{b.raw()}, f), f); },
          "a - b", a.raw(), 1);
      bool f = false;
      const std::int64_t xa = ref_shift_left_sat(a.raw(), A::kExponent - kE, f);
      const std::int64_t ya = ref_shift_left_sat(b.raw(), B::kExponent - kE, f);
      fx::clear_status();
      ASSERT_EQ(fx::compare(a, b), xa < ya ? -1 : (ya < xa ? 1 : 0)) << a.raw() << " " << b.raw();
      ASSERT_FALSE(fx::status().overflow);
    }
    fx::clear_status();
    ASSERT_EQ(static_cast<std::int64_t>((-a).raw()), -static_cast<std::int64_t>(a.raw()));
    ASSERT_FALSE(fx::status().overflow);
  }
}
}  // namespace

TEST_F(FixedReferenceTest, SumsDifferencesAndComparisonsMatch) {
  check_sums<F32<-30>, F32<-30>>();  // same format: 32-bit saturation
  check_sums<F32<-20>, F32<-30>>();  // mixed, exact alignment
  check_sums<F32<-30>, F32<-61>>();  // alignment by 31
  check_sums<F32<0>, F32<-40>>();    // alignment by 40: saturating
  check_sums<F64<-60>, F64<-60>>();  // int64 sums (Eigen's dot products)
  check_sums<F64<-50>, F32<-30>>();
}

TEST_F(FixedReferenceTest, DefaultConstructionIsTrivialAndValueInitialisationIsZero) {
  using Q = fx::Fixed<std::int32_t, -30>;
  static_assert(std::is_trivially_default_constructible_v<Q>);
  static_assert(std::is_trivially_copyable_v<Q>);
  static_assert(Eigen::NumTraits<Q>::RequireInitialization == 0);
  constexpr Q zero{};
  static_assert(zero.raw() == 0);
  const std::array<Q, 3> a{};
  for (const Q& q : a) EXPECT_EQ(q.raw(), 0);
  Q z;  // assigned before it is read, as every use must
  z = Q(0.5);
  EXPECT_EQ(z.raw(), 1 << 29);
}

namespace {
// sincos in plain int64 arithmetic (the same minimax polynomials, fixed.hpp): each
// product rounded half up by an arithmetic shift of the exact int64 product.
std::int64_t ref_mul(std::int64_t a, std::int64_t b, int k) { return (a * b + (std::int64_t{1} << (k - 1))) >> k; }
std::int64_t ref_cubic(std::int64_t z, std::int64_t c0, std::int64_t c1, std::int64_t c2, std::int64_t c3) {
  return c0 + ref_mul(z, c1 + ref_mul(z, c2 + ref_mul(z, c3, 31), 31), 31);
}
template <int E> void ref_sincos(fx::Fixed<std::int32_t, E> angle, std::int64_t& s_out, std::int64_t& c_out) {
  namespace d = fx::detail;
  std::int64_t x = static_cast<std::int64_t>(angle.raw()) * (std::int64_t{1} << (60 + E));
  int n = 0;
  while (x > d::kQuarterPiQ60) {
    x -= d::kHalfPiQ60;
    ++n;
  }
  while (x < -d::kQuarterPiQ60) {
    x += d::kHalfPiQ60;
    --n;
  }
  const std::int64_t r = ref_shift_right_round(x, 29);
  const std::int64_t a = r < 0 ? -r : r;
  const std::int64_t z = ref_mul(a, a, 31);
  const std::int64_t zp = ref_mul(z, ref_cubic(z, d::kSinP0, d::kSinP1, d::kSinP2, d::kSinP3), 33);
  const std::int64_t sa = ref_mul(a, (std::int64_t{1} << 31) + zp, 32);
  const std::int64_t s = r < 0 ? -sa : sa;
  const std::int64_t c = d::kOneQ30 + ref_mul(z, ref_cubic(z, d::kCosC0, d::kCosC1, d::kCosC2, d::kCosC3), 32);
  const std::array<std::int64_t, 4> sv{s, c, -s, -c};
  const std::array<std::int64_t, 4> cv{c, -s, -c, s};
  s_out = sv[static_cast<std::size_t>(n & 3)];
  c_out = cv[static_cast<std::size_t>(n & 3)];
}
template <int E> void check_sincos(std::int64_t step) {
  using A = fx::Fixed<std::int32_t, E>;
  for (std::int64_t raw = -A::kRawMax; raw <= A::kRawMax; raw += step) {
    const A a = A::from_raw(raw);
    fx::Trig s;
    fx::Trig c;
    fx::sincos(a, s, c);
    std::int64_t rs = 0;
    std::int64_t rc = 0;
    ref_sincos(a, rs, rc);
    ASSERT_EQ(s.raw(), rs) << raw;
    ASSERT_EQ(c.raw(), rc) << raw;
  }
}
}  // namespace

TEST_F(FixedReferenceTest, SinCosMatchesTheInt64Form) {
  check_sincos<-29>(1999);    // the joint angles' format, as FixedTest.SinCosErrorBound
  check_sincos<-29>(999983);  // another stride: other residues
  check_sincos<-30>(4099);
  check_sincos<-40>(7919);
  EXPECT_FALSE(fx::status().overflow);
}

TEST_F(FixedReferenceTest, Division64By32MatchesTheLibrary) {
  std::uint64_t seed = 99;
  std::vector<std::uint32_t> divisors{1, 2, 3, 0xFFFFU, 0x10000U, 0x10001U, 0x7FFFFFFFU, 0x80000000U, 0xFFFFFFFFU};
  for (int i = 0; i < 3000; ++i) {
    const int bits = 1 + static_cast<int>(next(seed) % 32U);
    divisors.push_back(static_cast<std::uint32_t>(next(seed) >> (64 - bits)) | 1U);
  }
  for (const std::uint32_t v : divisors) {
    for (int j = 0; j < 40; ++j) {
      // u1 < v: every high word from 0 to v - 1, dense near both ends
      const std::uint64_t r = next(seed);
      std::uint32_t u1 = static_cast<std::uint32_t>(r % v);
      if (j == 0) u1 = 0;
      if (j == 1) u1 = v - 1;
      const std::uint32_t u0 = j == 2 ? 0U : (j == 3 ? 0xFFFFFFFFU : static_cast<std::uint32_t>(next(seed)));
      const std::uint64_t u = (std::uint64_t{u1} << 32) | u0;
      std::uint32_t rem = 0;
      const std::uint32_t q = fx::detail::div_64_32(u1, u0, v, rem);
      ASSERT_EQ(q, u / v) << u << " / " << v;
      ASSERT_EQ(rem, u % v) << u << " % " << v;
    }
  }
}

namespace {
// quotient before the 64/32 path: shift, div_round, saturate.
template <class T, class A, class B> std::int64_t ref_quotient(A a, B b, bool& flag) {
  if (b.raw() == 0) {
    flag = true;
    return a.raw() == 0 ? 0 : (a.raw() < 0 ? -T::kRawMax : T::kRawMax);
  }
  constexpr int k = A::kExponent - B::kExponent - T::kExponent;
  std::int64_t n = a.raw();
  std::int64_t d = b.raw();
  if constexpr (k > 0) n = ref_shift_left_sat(n, k, flag);
  if constexpr (k < 0) {
    bool scaled_flag = false;  // not kept: a divisor too large means a quotient below 1 LSB
    d = ref_shift_left_sat(d, -k, scaled_flag);
    if (ref_magnitude(d) == static_cast<std::uint64_t>(kMax64)) return 0;
  }
  const std::uint64_t mn = ref_magnitude(n);
  const std::uint64_t md = ref_magnitude(d);
  const std::uint64_t q = mn / md;
  const std::uint64_t rem = mn - q * md;
  const std::uint64_t r = q + ((rem >= md - rem) ? 1U : 0U);
  const bool neg = (n < 0) != (d < 0);
  return ref_saturate<typename T::rep_type>(ref_with_sign(r, neg), flag);
}
template <class T, class A, class B> void check_quotient() {
  const auto as = operands(A::kRawMax);
  const auto bs = operands(B::kRawMax);
  for (std::size_t i = 0; i < as.size(); i += 3) {
    for (std::size_t j = i % 7; j < bs.size(); j += 61) {
      const A a = A::from_raw(as[i]);
      const B b = B::from_raw(bs[j]);
      fx::clear_status();
      const std::int64_t got = fx::quotient<T>(a, b).raw();
      const bool got_flag = fx::status().overflow;
      bool ref_flag = false;
      const std::int64_t want = ref_quotient<T>(a, b, ref_flag);
      ASSERT_EQ(got, want) << a.raw() << " / " << b.raw();
      ASSERT_EQ(got_flag, ref_flag) << a.raw() << " / " << b.raw();
    }
  }
}
}  // namespace

TEST_F(FixedReferenceTest, QuotientMatchesShiftThenDivRound) {
  check_quotient<F32<-14>, F32<-30>, F32<-37>>();  // beta = 1 / det A: k = 21
  check_quotient<F32<-31>, F32<-32>, F32<-28>>();  // position = coupling / mass: k = 27
  check_quotient<F32<-27>, F32<-26>, F32<-28>>();  // k = 29
  check_quotient<F32<-20>, F32<-20>, F32<-20>>();  // k = 20
  check_quotient<F32<-30>, F32<-30>, F32<0>>();    // k = 0
  check_quotient<F32<0>, F32<-30>, F32<-30>>();    // k = 0, large quotients
  check_quotient<F32<-31>, F32<-30>, F32<-30>>();  // k = 31
  check_quotient<F32<-40>, F32<-30>, F32<-30>>();  // k = 40: the general path
  check_quotient<F32<-20>, F32<-30>, F32<-20>>();  // k = -10: the divisor scaled
  check_quotient<F32<0>, F32<-60>, F32<0>>();      // k = -60: a scaled divisor saturates
  check_quotient<F32<-30>, F64<-60>, F32<-30>>();  // an int64 numerator: the general path
}
