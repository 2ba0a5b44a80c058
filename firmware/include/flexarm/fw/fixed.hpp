// Binary fixed point with the format in the type: Fixed<Rep, Exp> holds rep * 2^Exp.
// Header-only, constexpr, no heap, no exceptions and no floating point at run time (the
// only floating-point code is the consteval literal constructor, which the compiler runs).
//
// Rep is int32_t for every stored quantity (a Cortex-M3 has SMULL, 32x32 -> 64, and no
// 128-bit arithmetic) or int64_t for the exact intermediate of a product or a mixed sum.
// The arithmetic (docs/fixed-point.md, "The scalar"):
//   - a * b of two int32 formats is exact: Fixed<int64_t, Ea + Eb>. A product with an
//     int64 operand does not compile: narrow it to a named 32-bit format first.
//   - a + b, a - b: the same int32 format stays int32 (saturating); anything else is
//     exact in int64 at the finer exponent (saturating).
//   - Fixed<R, E>(other): explicit conversion, round to nearest, ties away from zero,
//     saturating to the symmetric range [-max, max] of R (negation never overflows).
//   - quotient<T>(a, b): a / b rounded to nearest (ties away) in T's format; b == 0 gives
//     T's saturated value with a's sign (0 for 0 / 0) and sets the status flags.
//   - comparisons are exact across formats.
// Every saturation sets the sticky status flags (fx::status(), like IEEE 754's exception
// flags); the control law turns a set flag into a fault, so no value wraps silently.
// In a constant expression an overflow is a compile error.
#pragma once

#include <concepts>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace flexarm::fx {

/// Sticky arithmetic status (single-threaded firmware: one instance per core).
struct Status {
  bool overflow = false;     ///< a result saturated
  bool div_by_zero = false;  ///< a quotient had a zero divisor
};

namespace detail {
inline Status g_status{};  // NOLINT(cppcoreguidelines-avoid-non-const-global-variables)

// Not constexpr on purpose: reaching it in a constant expression is a compile error.
inline void flag_overflow() { g_status.overflow = true; }
inline void flag_div_by_zero() {
  g_status.div_by_zero = true;
  g_status.overflow = true;
}

template <class Rep> inline constexpr std::int64_t kMax = static_cast<std::int64_t>(std::numeric_limits<Rep>::max());

constexpr std::uint64_t magnitude(std::int64_t v) {
  return v < 0 ? static_cast<std::uint64_t>(-(v + 1)) + 1U : static_cast<std::uint64_t>(v);
}
constexpr std::int64_t with_sign(std::uint64_t mag, bool negative) {
  // mag <= 2^63 - 1 here (callers saturate first)
  return negative ? -static_cast<std::int64_t>(mag) : static_cast<std::int64_t>(mag);
}

// The primitives below are written for short code on a Cortex-M3 at -O2 (no 64-bit
// instructions: every int64 operation is a pair of 32-bit ones): the common case is a few
// instructions inline, the saturation is a cold out-of-line call (docs/fixed-point.md,
// "Cost on the Cortex-M3"). tests/unit/fixed/fixed_test.cpp checks them against the
// straightforward reference forms, bit for bit.

/// The saturated value of v for Rep (|v| > kMax<Rep>), flagged. Out of line: never the
/// path a healthy cycle takes.
template <class Rep> [[gnu::cold, gnu::noinline]] constexpr std::int64_t saturated(std::int64_t v) {
  flag_overflow();
  return v < 0 ? -kMax<Rep> : kMax<Rep>;
}

/// Clamp to [-kMax<Rep>, kMax<Rep>], flagging a saturation.
template <class Rep> [[gnu::always_inline]] constexpr std::int64_t saturate(std::int64_t v) {
  if constexpr (std::is_same_v<Rep, std::int32_t>) {
    // Fits int32 and is not INT32_MIN: one compare of the high word with the low word's
    // sign (cmp hi, lo, asr #31) and one of the low word.
    const auto lo = static_cast<std::int32_t>(v);
    if (lo == v && lo != std::numeric_limits<std::int32_t>::min()) return v;
  } else {
    if (v != std::numeric_limits<std::int64_t>::min()) return v;
  }
  return saturated<Rep>(v);
}

/// v * 2^-k, k >= 0, rounded to nearest, ties away from zero. Without the magnitude:
/// for v >= 0, floor((v + half) / 2^k) (unsigned, cannot wrap); for v < 0,
/// floor((v + half - 1) / 2^k) (an arithmetic shift), which equals
/// -floor((|v| + half) / 2^k) because 2^k - half = half.
[[gnu::always_inline]] constexpr std::int64_t shift_right_round(std::int64_t v, int k) {
  if (k == 0) return v;
  if (k > 63) return 0;
  const std::uint64_t half = std::uint64_t{1} << (k - 1);
  if (v >= 0) return static_cast<std::int64_t>((static_cast<std::uint64_t>(v) + half) >> k);
  return (v + static_cast<std::int64_t>(half - 1U)) >> k;
}

inline constexpr std::int64_t kTop64 = std::numeric_limits<std::int64_t>::max();

/// The saturated value of v * 2^k for a v != 0 whose product does not fit, flagged.
[[gnu::cold, gnu::noinline]] inline std::int64_t shifted_saturated(std::int64_t v) {
  flag_overflow();
  return v < 0 ? -kTop64 : kTop64;
}

/// v * 2^k, k >= 0, saturating to the symmetric int64 range.
[[gnu::always_inline]] constexpr std::int64_t shift_left_sat(std::int64_t v, int k) {
  if (k == 0) return v;
  if (k >= 63) return v == 0 ? 0 : shifted_saturated(v);
  const std::int64_t lim = kTop64 >> k;
  if (v > lim || v < -lim) return shifted_saturated(v);
  return v * (std::int64_t{1} << k);
}

/// raw * 2^K, K >= 0: exact (no test) for an int32 raw and K <= 31 (|result| < 2^62),
/// else saturating.
template <int K, class R> [[gnu::always_inline]] constexpr std::int64_t aligned(R raw) {
  static_assert(K >= 0);
  if constexpr (std::is_same_v<R, std::int32_t> && K <= 31) {
    return static_cast<std::int64_t>(raw) * (std::int64_t{1} << K);
  } else {
    return shift_left_sat(raw, K);
  }
}
/// True when aligned<K>(raw of R) is exact without a test.
template <int K, class R> inline constexpr bool kAlignedExact = std::is_same_v<R, std::int32_t>&& K >= 0 && K <= 31;

/// v * 2^k for any k (left: saturating, right: rounded).
[[gnu::always_inline]] constexpr std::int64_t rescale(std::int64_t v, int k) {
  return k >= 0 ? shift_left_sat(v, k) : shift_right_round(v, -k);
}

/// a + b saturated to the symmetric int64 range (a flagged saturation out of line).
[[gnu::cold, gnu::noinline]] inline std::int64_t sum_saturated(std::int64_t a) {
  flag_overflow();
  return a < 0 ? -kTop64 : kTop64;
}
/// add_sat's exact test, out of line: reached only when r = a + b (modulo 2^64) has its
/// high word INT32_MIN or the high words say the sum overflowed; a = r - b (modulo 2^64).
[[gnu::cold, gnu::noinline]] constexpr std::int64_t sum_checked(std::int64_t r, std::int64_t b) {
  const auto a = static_cast<std::int64_t>(static_cast<std::uint64_t>(r) - static_cast<std::uint64_t>(b));
  if (((a ^ r) & (b ^ r)) < 0 || r == std::numeric_limits<std::int64_t>::min()) return sum_saturated(a);
  return r;
}
/// a + b, saturated (flagged) on an overflow or INT64_MIN, as the form
/// `__builtin_add_overflow(a, b, &r) || r == INT64_MIN` (fixed_reference_test). The fast
/// test reads the high words only: an overflow is a sum whose sign differs from both
/// operands' (one eor/eor/tst on the Cortex-M3, where GCC materialises the builtin's flag
/// in a register), INT64_MIN has the high word INT32_MIN (then sum_checked decides).
[[gnu::always_inline]] constexpr std::int64_t add_sat(std::int64_t a, std::int64_t b) {
  const auto r = static_cast<std::int64_t>(static_cast<std::uint64_t>(a) + static_cast<std::uint64_t>(b));
  const auto ah = static_cast<std::int32_t>(a >> 32);
  const auto bh = static_cast<std::int32_t>(b >> 32);
  const auto rh = static_cast<std::int32_t>(r >> 32);
  if (((ah ^ rh) & (bh ^ rh)) < 0 || rh == std::numeric_limits<std::int32_t>::min()) return sum_checked(r, b);
  return r;
}

/// round(n / d), ties away from zero, d != 0; |n|, |d| <= 2^63 - 1.
constexpr std::int64_t div_round(std::int64_t n, std::int64_t d) {
  const std::uint64_t mn = magnitude(n);
  const std::uint64_t md = magnitude(d);
  const std::uint64_t q = mn / md;
  const std::uint64_t rem = mn - q * md;
  const std::uint64_t r = q + ((rem >= md - rem) ? 1U : 0U);  // rem >= d / 2 (exactly, no overflow)
  const bool neg = (n < 0) != (d < 0);
  if (r > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    flag_overflow();
    return neg ? -std::numeric_limits<std::int64_t>::max() : std::numeric_limits<std::int64_t>::max();
  }
  return with_sign(r, neg);
}

/// (u1 * 2^32 + u0) / v and its remainder, for u1 < v (so the quotient fits 32 bits):
/// two 32/16-bit digit steps on the normalised divisor, one UDIV each (Hacker's Delight,
/// 2nd ed., 9-4, divlu). Inline and about 40 instructions on a Cortex-M3, where the
/// library's 64-bit division (__aeabi_uldivmod) does the same behind two calls.
[[gnu::always_inline]] constexpr std::uint32_t div_64_32(std::uint32_t u1, std::uint32_t u0, std::uint32_t v,
                                                         std::uint32_t& rem) {
  constexpr std::uint32_t kB = 65536;
  const int s = __builtin_clz(v);  // v > u1 >= 0
  v <<= s;
  const std::uint32_t vn1 = v >> 16;
  const std::uint32_t vn0 = v & 0xFFFFU;
  const std::uint32_t un32 = s == 0 ? u1 : (u1 << s) | (u0 >> (32 - s));
  const std::uint32_t un10 = u0 << s;
  const std::uint32_t un1 = un10 >> 16;
  const std::uint32_t un0 = un10 & 0xFFFFU;
  std::uint32_t q1 = un32 / vn1;
  std::uint32_t rhat = un32 - q1 * vn1;
  while (q1 >= kB || q1 * vn0 > kB * rhat + un1) {
    --q1;
    rhat += vn1;
    if (rhat >= kB) break;
  }
  const std::uint32_t un21 = un32 * kB + un1 - q1 * v;  // modulo 2^32: the true value is < v
  std::uint32_t q0 = un21 / vn1;
  rhat = un21 - q0 * vn1;
  while (q0 >= kB || q0 * vn0 > kB * rhat + un0) {
    --q0;
    rhat += vn1;
    if (rhat >= kB) break;
  }
  rem = (un21 * kB + un0 - q0 * v) >> s;
  return q1 * kB + q0;
}

constexpr int min_int(int a, int b) { return a < b ? a : b; }

/// v / 2^k rounded (ties away) and saturated to int32, flagged: the general form of an
/// int64-to-int32 conversion, out of line (Fixed's convert keeps the common case inline).
[[gnu::noinline]] constexpr std::int32_t narrow_rounded(std::int64_t v, int k) {
  return static_cast<std::int32_t>(saturate<std::int32_t>(shift_right_round(v, k)));
}
}  // namespace detail

/// Current sticky status.
inline Status status() { return detail::g_status; }
/// Clears the sticky status (the control law does so at the start of every step).
inline void clear_status() { detail::g_status = Status{}; }

template <class Rep, int Exp> class Fixed {
  static_assert(std::is_same_v<Rep, std::int32_t> || std::is_same_v<Rep, std::int64_t>,
                "Fixed: storage is int32_t (stored quantities) or int64_t (exact intermediates)");

 public:
  using rep_type = Rep;
  static constexpr int kExponent = Exp;
  static constexpr std::int64_t kRawMax = detail::kMax<Rep>;

  /// Default-initialised like a float: the value is indeterminate until assigned (no
  /// zero fill of every Eigen matrix of Fixed before its assignment; docs/fixed-point.md).
  /// Value-initialisation, Fixed{} or S{}, gives 0.
  constexpr Fixed() = default;

  /// From an integer (exact, saturating). Always inlined: a constant (S(1), I(k) with k
  /// known) then folds to its raw value instead of a run-time rescale (docs/cross.md).
  template <std::integral I>
  [[gnu::always_inline]] constexpr explicit Fixed(I v)
      : raw_(static_cast<Rep>(detail::saturate<Rep>(detail::rescale(static_cast<std::int64_t>(v), -Exp)))) {}

  /// A literal, evaluated by the compiler: round to nearest, ties away from zero. A value
  /// outside the format is a compile error (not a constant expression).
  consteval Fixed(double v) : raw_(literal(v)) {}  // NOLINT(google-explicit-constructor)

  /// From another format: round to nearest (ties away), saturating.
  template <class R2, int E2>
  [[gnu::always_inline]] constexpr explicit Fixed(Fixed<R2, E2> o) : raw_(convert<R2, E2>(o.raw())) {}

  /// From a raw value (saturating).
  [[gnu::always_inline]] static constexpr Fixed from_raw(std::int64_t r) {
    return from_raw_exact(static_cast<Rep>(detail::saturate<Rep>(r)));
  }
  /// From a raw value the caller has kept inside [-kRawMax, kRawMax] (no test).
  [[gnu::always_inline]] static constexpr Fixed from_raw_exact(Rep r) {
    Fixed f;
    f.raw_ = r;
    return f;
  }
  static constexpr Fixed max() { return from_raw(kRawMax); }
  static constexpr Fixed lsb() { return from_raw(1); }

  [[nodiscard]] constexpr Rep raw() const { return raw_; }

  /// Exact: the range is symmetric (the unsigned negation only avoids undefined behaviour).
  [[gnu::always_inline]] constexpr Fixed operator-() const {
    using U = std::make_unsigned_t<Rep>;
    return from_raw_exact(static_cast<Rep>(U{0} - static_cast<U>(raw_)));
  }
  constexpr Fixed operator+() const { return *this; }

  template <class R2, int E2> constexpr Fixed& operator+=(Fixed<R2, E2> o) { return *this = Fixed(*this + o); }
  template <class R2, int E2> constexpr Fixed& operator-=(Fixed<R2, E2> o) { return *this = Fixed(*this - o); }

 private:
  static consteval Rep literal(double v) {
    double x = v;
    for (int i = 0; i < -Exp; ++i) x *= 2.0;  // exact: powers of two
    for (int i = 0; i < Exp; ++i) x /= 2.0;
    const double lim = static_cast<double>(kRawMax);
    if (!(x <= lim + 0.5 && x >= -lim - 0.5)) detail::flag_overflow();  // compile error
    // Round to nearest, ties away: truncate, then step away from zero on a half or more.
    const auto t = static_cast<std::int64_t>(x);
    const double frac = x - static_cast<double>(t);
    const std::int64_t r = frac >= 0.5 ? t + 1 : (frac <= -0.5 ? t - 1 : t);
    return static_cast<Rep>(r);
  }

  /// raw of Fixed<R2, E2> in this format: rounded (ties away), saturated.
  template <class R2, int E2> [[gnu::always_inline]] static constexpr Rep convert(R2 r) {
    constexpr int k = E2 - Exp;
    if constexpr (k >= 0) {
      return static_cast<Rep>(detail::saturate<Rep>(detail::aligned<k>(r)));
    } else if constexpr (std::is_same_v<R2, std::int32_t> && k >= -31) {
      // In 32 bits: |result| <= 2^30, inside every format (as shift_right_round).
      constexpr std::uint32_t kHalf = std::uint32_t{1} << (-k - 1);
      if (r >= 0) return static_cast<Rep>((static_cast<std::uint32_t>(r) + kHalf) >> -k);
      return static_cast<Rep>((r + static_cast<std::int32_t>(kHalf - 1U)) >> -k);
    } else if constexpr (std::is_same_v<Rep, std::int32_t> && k >= -31) {
      // int64 to int32, right by 1..31: for |r| < 2^(30 - k) the rounded result is below
      // 2^30 in magnitude (no saturation test) and is the low word of (r + half - [r < 0])
      // >> -k, branch-free; otherwise (rarely) the general form. The same value and flag
      // as shift_right_round + saturate (fixed_reference_test).
      if ((r >> (30 - k)) == (r >> 63)) {
        constexpr std::int64_t kHalf = std::int64_t{1} << (-k - 1);
        const std::int64_t t = r + kHalf + (r >> 63);
        return static_cast<Rep>(static_cast<std::uint64_t>(t) >> -k);
      }
      return detail::narrow_rounded(r, -k);
    } else {
      return static_cast<Rep>(detail::saturate<Rep>(detail::shift_right_round(r, -k)));
    }
  }

  Rep raw_;  // no initialiser: see the default constructor
};

template <class T> struct is_fixed : std::false_type {};
template <class R, int E> struct is_fixed<Fixed<R, E>> : std::true_type {};
template <class T> inline constexpr bool is_fixed_v = is_fixed<T>::value;

// --- arithmetic --------------------------------------------------------------------------

template <class R1, int E1, class R2, int E2>
[[gnu::always_inline]] constexpr auto operator*(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  static_assert(std::is_same_v<R1, std::int32_t> && std::is_same_v<R2, std::int32_t>,
                "fixed-point product of a 64-bit intermediate: convert it to a named 32-bit format first");
  // |a.raw * b.raw| <= (2^31 - 1)^2 < 2^63 - 1: exact.
  return Fixed<std::int64_t, E1 + E2>::from_raw_exact(static_cast<std::int64_t>(a.raw()) * b.raw());
}

template <class R1, int E1, class R2, int E2>
[[gnu::always_inline]] constexpr auto operator+(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  if constexpr (E1 == E2 && std::is_same_v<R1, std::int32_t> && std::is_same_v<R2, std::int32_t>) {
    // Saturating in 32 bits: an overflow (both operands of a's sign) or INT32_MIN.
    std::int32_t r = 0;
    if (__builtin_add_overflow(a.raw(), b.raw(), &r) || r == std::numeric_limits<std::int32_t>::min()) {
      return Fixed<std::int32_t, E1>::from_raw_exact(
          static_cast<std::int32_t>(detail::saturated<std::int32_t>(a.raw())));
    }
    return Fixed<std::int32_t, E1>::from_raw_exact(r);
  } else {
    constexpr int kE = detail::min_int(E1, E2);
    const std::int64_t x = detail::aligned<E1 - kE>(a.raw());
    const std::int64_t y = detail::aligned<E2 - kE>(b.raw());
    if constexpr (detail::kAlignedExact<E1 - kE, R1> && detail::kAlignedExact<E2 - kE, R2>) {
      return Fixed<std::int64_t, kE>::from_raw_exact(x + y);  // |x|, |y| < 2^62
    } else {
      return Fixed<std::int64_t, kE>::from_raw_exact(detail::add_sat(x, y));
    }
  }
}

template <class R1, int E1, class R2, int E2>
[[gnu::always_inline]] constexpr auto operator-(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  if constexpr (E1 == E2 && std::is_same_v<R1, std::int32_t> && std::is_same_v<R2, std::int32_t>) {
    std::int32_t r = 0;
    if (__builtin_sub_overflow(a.raw(), b.raw(), &r) || r == std::numeric_limits<std::int32_t>::min()) {
      return Fixed<std::int32_t, E1>::from_raw_exact(
          static_cast<std::int32_t>(detail::saturated<std::int32_t>(a.raw())));
    }
    return Fixed<std::int32_t, E1>::from_raw_exact(r);
  } else {
    return a + (-b);
  }
}

/// Exact three-way comparison across formats.
template <class R1, int E1, class R2, int E2>
[[gnu::always_inline]] constexpr int compare(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  std::int64_t x = a.raw();
  std::int64_t y = b.raw();
  if constexpr (E1 != E2 && detail::kAlignedExact<E1 - detail::min_int(E1, E2), R1> &&
                detail::kAlignedExact<E2 - detail::min_int(E1, E2), R2>) {
    constexpr int kE = detail::min_int(E1, E2);  // exact: no saturation, no flag
    x = detail::aligned<E1 - kE>(a.raw());
    y = detail::aligned<E2 - kE>(b.raw());
  } else if constexpr (E1 != E2) {
    // Align without flagging: a saturated operand keeps its sign, so the order is right
    // unless both saturate (|values| beyond 2^63 LSBs of the finer format: not reached by
    // 32-bit operands whose exponents differ by less than 32).
    constexpr int kE = detail::min_int(E1, E2);
    const Status saved = detail::g_status;
    x = detail::shift_left_sat(x, E1 - kE);
    y = detail::shift_left_sat(y, E2 - kE);
    if (!std::is_constant_evaluated()) detail::g_status = saved;
  }
  return x < y ? -1 : (y < x ? 1 : 0);
}
template <class R1, int E1, class R2, int E2> constexpr bool operator<(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  return compare(a, b) < 0;
}
template <class R1, int E1, class R2, int E2> constexpr bool operator>(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  return compare(a, b) > 0;
}
template <class R1, int E1, class R2, int E2> constexpr bool operator<=(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  return compare(a, b) <= 0;
}
template <class R1, int E1, class R2, int E2> constexpr bool operator>=(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  return compare(a, b) >= 0;
}
template <class R1, int E1, class R2, int E2> constexpr bool operator==(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  return compare(a, b) == 0;
}
template <class R1, int E1, class R2, int E2> constexpr bool operator!=(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  return compare(a, b) != 0;
}

/// a / b in T's format, rounded to nearest (ties away). b == 0: T's saturated value with
/// a's sign (0 for 0 / 0), and the status flags overflow and div_by_zero are set.
/// Error bound: 0.5 LSB of T for exact operands.
template <class T, class R1, int E1, class R2, int E2> constexpr T quotient(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  using RT = typename T::rep_type;
  constexpr int kET = T::kExponent;
  if (b.raw() == 0) {
    detail::flag_div_by_zero();
    return T::from_raw(a.raw() == 0 ? 0 : (a.raw() < 0 ? -T::kRawMax : T::kRawMax));
  }
  // raw_T = round(a.raw * 2^(E1 - E2 - ET) / b.raw)
  constexpr int k = E1 - E2 - kET;
  if constexpr (std::is_same_v<RT, std::int32_t> && std::is_same_v<R2, std::int32_t> && detail::kAlignedExact<k, R1>) {
    // The firmware's case (int32 operands, k = 21..29): |a| * 2^k is exact in 62 bits and
    // |b| fits 32 bits. A quotient of 2^32 or more saturates T anyway; below, one
    // 64/32 division gives it and its remainder. The same value as div_round.
    const std::uint64_t mn = static_cast<std::uint64_t>(detail::magnitude(a.raw())) << k;
    const auto md = static_cast<std::uint32_t>(detail::magnitude(b.raw()));
    const bool neg = (a.raw() < 0) != (b.raw() < 0);
    const auto hi = static_cast<std::uint32_t>(mn >> 32);
    if (hi >= md) return T::from_raw_exact(static_cast<RT>(detail::saturated<RT>(neg ? -1 : 1)));
    std::uint32_t rem = 0;
    const std::uint32_t q = detail::div_64_32(hi, static_cast<std::uint32_t>(mn), md, rem);
    const std::uint64_t r = std::uint64_t{q} + ((rem >= md - rem) ? 1U : 0U);  // rem >= b / 2, ties away
    if (r > static_cast<std::uint64_t>(T::kRawMax))
      return T::from_raw_exact(static_cast<RT>(detail::saturated<RT>(neg ? -1 : 1)));
    const auto r32 = static_cast<std::int32_t>(r);
    return T::from_raw_exact(neg ? -r32 : r32);
  }
  std::int64_t n = a.raw();
  std::int64_t d = b.raw();
  if constexpr (k > 0) {
    n = detail::shift_left_sat(n, k);
  } else if constexpr (k < 0) {
    // Scaling the divisor up loses nothing; if it saturates the quotient is below 1 LSB.
    const Status saved = detail::g_status;
    const std::int64_t dd = detail::shift_left_sat(d, -k);
    if (detail::magnitude(dd) == static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      if (!std::is_constant_evaluated()) detail::g_status = saved;
      return T::from_raw(0);
    }
    d = dd;
  }
  return T::from_raw(detail::saturate<RT>(detail::div_round(n, d)));
}

template <class R, int E> constexpr Fixed<R, E> abs(Fixed<R, E> x) { return x.raw() < 0 ? -x : x; }
template <class R, int E> constexpr bool isfinite(Fixed<R, E> /*x*/) { return true; }  // saturation is flagged instead

// --- sine and cosine ---------------------------------------------------------------------
// Argument: an int32 format in radians, Q2.29 or finer (E <= -29: |angle| < 4 rad).
// Result: Q1.30 (Fixed<int32_t, -30>), sin and cos together.
// Method: the angle is taken exactly to Q-60 (int64), reduced to |r| <= pi/4 by at most
// a few subtractions of pi/2 (quadrant n) and rounded to Q-31; on a = |r| and z = a^2,
// sin a = a (1 + z P(z)) and cos a = 1 + z C(z) with cubic minimax polynomials P and C
// (Remez exchange on [0, pi/4], docs/fixed-point.md "The scalar"), in Horner form, each
// product one 32x32 -> 64 multiply rounded half up; sin takes r's sign last (exactly
// odd). No division. Error <= 1 LSB of Q1.30, measured and asserted by
// tests/unit/fixed/fixed_test.cpp (docs/fixed-point.md).
using Trig = Fixed<std::int32_t, -30>;

namespace detail {
inline constexpr std::int64_t kHalfPiQ60 = 1811004864519280711;    // round(pi/2 * 2^60)
inline constexpr std::int64_t kQuarterPiQ60 = 905502432259640355;  // round(pi/4 * 2^60)
// Minimax coefficients (Remez exchange on a in [0, pi/4]; with these rounded values the
// polynomials' absolute error is 1.3e-11 for sin, 8.5e-11 for cos; docs/fixed-point.md
// "The scalar"):
// sin a = a + a z (P0 + P1 z + P2 z^2 + P3 z^3), Q-33 (P0 ~ -1/6, P1 ~ 1/120, ...);
// cos a = 1 + z (C0 + C1 z + C2 z^2 + C3 z^3), Q-31 (C0 ~ -1/2, C1 ~ 1/24, ...).
inline constexpr std::int32_t kSinP0 = -1431655762;
inline constexpr std::int32_t kSinP1 = 71582745;
inline constexpr std::int32_t kSinP2 = -1704161;
inline constexpr std::int32_t kSinP3 = 23330;
inline constexpr std::int32_t kCosC0 = -1073741818;
inline constexpr std::int32_t kCosC1 = 89478392;
inline constexpr std::int32_t kCosC2 = -2982160;
inline constexpr std::int32_t kCosC3 = 52378;
inline constexpr std::int64_t kOneQ30 = std::int64_t{1} << 30;

/// floor((a * b + 2^(K-1)) / 2^K): the product rounded half up, one SMULL, 1 <= K <= 62,
/// for a result that fits int32. The shift is written on the two words (as a 64-bit
/// shift GCC keeps the high word and multiplies the next product in 64 bits).
template <int K> [[gnu::always_inline]] constexpr std::int32_t mul_round(std::int32_t a, std::int32_t b) {
  static_assert(K >= 1 && K <= 62);
  const std::int64_t p = static_cast<std::int64_t>(a) * b + (std::int64_t{1} << (K - 1));
  const auto hi = static_cast<std::int32_t>(p >> 32);
  if constexpr (K >= 32) {
    return hi >> (K - 32);
  } else {
    const auto lo = static_cast<std::uint32_t>(p);
    return static_cast<std::int32_t>((lo >> K) | (static_cast<std::uint32_t>(hi) << (32 - K)));
  }
}
/// round(a * b / 2^K) for a, b >= 0 (half up), one UMULL, 1 <= K <= 32.
template <int K> [[gnu::always_inline]] constexpr std::uint32_t mul_pos_round(std::uint32_t a, std::uint32_t b) {
  static_assert(K >= 1 && K <= 32);
  const std::uint64_t p = static_cast<std::uint64_t>(a) * b + (std::uint64_t{1} << (K - 1));
  const auto hi = static_cast<std::uint32_t>(p >> 32);
  if constexpr (K == 32) {
    return hi;
  } else {
    return (static_cast<std::uint32_t>(p) >> K) | (hi << (32 - K));
  }
}
/// c0 + z (c1 + z (c2 + z c3)), z and the result in the coefficients' format times Q-31.
[[gnu::always_inline]] constexpr std::int32_t cubic(std::int32_t z, std::int32_t c0, std::int32_t c1, std::int32_t c2,
                                                    std::int32_t c3) {
  std::int32_t p = c2 + mul_round<31>(z, c3);
  p = c1 + mul_round<31>(z, p);
  return c0 + mul_round<31>(z, p);
}
}  // namespace detail

template <class R, int E> constexpr void sincos(Fixed<R, E> angle, Trig& sin_out, Trig& cos_out) {
  // The angle goes exactly to Q-60 in int64: 31 + 60 + E bits, so E <= -29 (|angle| < 4 rad).
  static_assert(std::is_same_v<R, std::int32_t> && E <= -29 && E >= -60,
                "sincos: a 32-bit angle format of at most 2 integer bits");
  std::int64_t x = static_cast<std::int64_t>(angle.raw()) * (std::int64_t{1} << (60 + E));  // exact Q-60
  int n = 0;
  while (x > detail::kQuarterPiQ60) {
    x -= detail::kHalfPiQ60;
    ++n;
  }
  while (x < -detail::kQuarterPiQ60) {
    x += detail::kHalfPiQ60;
    --n;
  }
  const auto r = static_cast<std::int32_t>(detail::shift_right_round(x, 29));  // Q-31, |r| <= pi/4 < 2^31
  const auto a = static_cast<std::uint32_t>(r < 0 ? -r : r);
  const auto z = static_cast<std::int32_t>(detail::mul_pos_round<31>(a, a));  // a^2, Q-31, <= 0.62
  // sin: z P(z) in Q-31 (in [-0.11, 0]), 1 + z P(z) in (0, 1] Q-31, times a to Q-30.
  const std::int32_t zp =
      detail::mul_round<33>(z, detail::cubic(z, detail::kSinP0, detail::kSinP1, detail::kSinP2, detail::kSinP3));
  const std::uint32_t one_zp = (std::uint32_t{1} << 31) + static_cast<std::uint32_t>(zp);  // modulo 2^32: zp <= 0
  const auto sa = static_cast<std::int32_t>(detail::mul_pos_round<32>(a, one_zp));
  const std::int32_t s = r < 0 ? -sa : sa;
  // cos: 1 + z C(z), z C(z) to Q-30 (in [-0.3, 0]).
  const std::int32_t c =
      static_cast<std::int32_t>(detail::kOneQ30) +
      detail::mul_round<32>(z, detail::cubic(z, detail::kCosC0, detail::kCosC1, detail::kCosC2, detail::kCosC3));
  // |s|, |c| <= 2^30: inside Q1.30, no saturation test.
  switch (n & 3) {
    case 0:
      sin_out = Trig::from_raw_exact(s);
      cos_out = Trig::from_raw_exact(c);
      break;
    case 1:
      sin_out = Trig::from_raw_exact(c);
      cos_out = Trig::from_raw_exact(-s);
      break;
    case 2:
      sin_out = Trig::from_raw_exact(-s);
      cos_out = Trig::from_raw_exact(-c);
      break;
    default:
      sin_out = Trig::from_raw_exact(-c);
      cos_out = Trig::from_raw_exact(s);
      break;
  }
}
template <class R, int E> constexpr Trig sin(Fixed<R, E> angle) {
  Trig s;
  Trig c;
  sincos(angle, s, c);
  return s;
}
template <class R, int E> constexpr Trig cos(Fixed<R, E> angle) {
  Trig s;
  Trig c;
  sincos(angle, s, c);
  return c;
}

}  // namespace flexarm::fx
