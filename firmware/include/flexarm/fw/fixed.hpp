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

template <class Rep>
inline constexpr std::int64_t kMax = static_cast<std::int64_t>(std::numeric_limits<Rep>::max());

constexpr std::uint64_t magnitude(std::int64_t v) {
  return v < 0 ? static_cast<std::uint64_t>(-(v + 1)) + 1U : static_cast<std::uint64_t>(v);
}
constexpr std::int64_t with_sign(std::uint64_t mag, bool negative) {
  // mag <= 2^63 - 1 here (callers saturate first)
  return negative ? -static_cast<std::int64_t>(mag) : static_cast<std::int64_t>(mag);
}

/// Clamp to [-kMax<Rep>, kMax<Rep>], flagging a saturation.
template <class Rep>
constexpr std::int64_t saturate(std::int64_t v) {
  if (v > kMax<Rep>) {
    flag_overflow();
    return kMax<Rep>;
  }
  if (v < -kMax<Rep>) {
    flag_overflow();
    return -kMax<Rep>;
  }
  return v;
}

/// v * 2^-k, k >= 0, rounded to nearest, ties away from zero.
constexpr std::int64_t shift_right_round(std::int64_t v, int k) {
  if (k == 0) return v;
  if (k > 63) return 0;
  const std::uint64_t mag = magnitude(v);
  const std::uint64_t half = std::uint64_t{1} << (k - 1);
  const std::uint64_t r = k == 64 ? 0U : (mag >> k) + (((mag & ((half << 1) - 1U)) >= half) ? 1U : 0U);
  return with_sign(r, v < 0);
}

/// v * 2^k, k >= 0, saturating to the symmetric int64 range.
constexpr std::int64_t shift_left_sat(std::int64_t v, int k) {
  if (v == 0 || k == 0) return v;
  constexpr std::int64_t kTop = std::numeric_limits<std::int64_t>::max();
  if (k >= 63 || magnitude(v) > static_cast<std::uint64_t>(kTop >> k)) {
    flag_overflow();
    return v < 0 ? -kTop : kTop;
  }
  return v * (std::int64_t{1} << k);
}

/// v * 2^k for any k (left: saturating, right: rounded).
constexpr std::int64_t rescale(std::int64_t v, int k) {
  return k >= 0 ? shift_left_sat(v, k) : shift_right_round(v, -k);
}

constexpr std::int64_t add_sat(std::int64_t a, std::int64_t b) {
  std::int64_t r = 0;
  if (__builtin_add_overflow(a, b, &r) || r == std::numeric_limits<std::int64_t>::min()) {
    flag_overflow();
    return a < 0 ? -std::numeric_limits<std::int64_t>::max() : std::numeric_limits<std::int64_t>::max();
  }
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

constexpr int min_int(int a, int b) { return a < b ? a : b; }
}  // namespace detail

/// Current sticky status.
inline Status status() { return detail::g_status; }
/// Clears the sticky status (the control law does so at the start of every step).
inline void clear_status() { detail::g_status = Status{}; }

template <class Rep, int Exp>
class Fixed {
  static_assert(std::is_same_v<Rep, std::int32_t> || std::is_same_v<Rep, std::int64_t>,
                "Fixed: storage is int32_t (stored quantities) or int64_t (exact intermediates)");

 public:
  using rep_type = Rep;
  static constexpr int kExponent = Exp;
  static constexpr std::int64_t kRawMax = detail::kMax<Rep>;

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
  constexpr explicit Fixed(Fixed<R2, E2> o)
      : raw_(static_cast<Rep>(detail::saturate<Rep>(detail::rescale(static_cast<std::int64_t>(o.raw()), E2 - Exp)))) {}

  /// From a raw value (saturating).
  static constexpr Fixed from_raw(std::int64_t r) {
    Fixed f;
    f.raw_ = static_cast<Rep>(detail::saturate<Rep>(r));
    return f;
  }
  static constexpr Fixed max() { return from_raw(kRawMax); }
  static constexpr Fixed lsb() { return from_raw(1); }

  [[nodiscard]] constexpr Rep raw() const { return raw_; }

  constexpr Fixed operator-() const { return from_raw(-static_cast<std::int64_t>(raw_)); }
  constexpr Fixed operator+() const { return *this; }

  template <class R2, int E2>
  constexpr Fixed& operator+=(Fixed<R2, E2> o) { return *this = Fixed(*this + o); }
  template <class R2, int E2>
  constexpr Fixed& operator-=(Fixed<R2, E2> o) { return *this = Fixed(*this - o); }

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

  Rep raw_ = 0;
};

template <class T>
struct is_fixed : std::false_type {};
template <class R, int E>
struct is_fixed<Fixed<R, E>> : std::true_type {};
template <class T>
inline constexpr bool is_fixed_v = is_fixed<T>::value;

// --- arithmetic --------------------------------------------------------------------------

template <class R1, int E1, class R2, int E2>
constexpr auto operator*(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  static_assert(std::is_same_v<R1, std::int32_t> && std::is_same_v<R2, std::int32_t>,
                "fixed-point product of a 64-bit intermediate: convert it to a named 32-bit format first");
  return Fixed<std::int64_t, E1 + E2>::from_raw(static_cast<std::int64_t>(a.raw()) * b.raw());
}

template <class R1, int E1, class R2, int E2>
constexpr auto operator+(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  if constexpr (E1 == E2 && std::is_same_v<R1, std::int32_t> && std::is_same_v<R2, std::int32_t>) {
    return Fixed<std::int32_t, E1>::from_raw(static_cast<std::int64_t>(a.raw()) + b.raw());
  } else {
    constexpr int kE = detail::min_int(E1, E2);
    return Fixed<std::int64_t, kE>::from_raw(
        detail::add_sat(detail::shift_left_sat(a.raw(), E1 - kE), detail::shift_left_sat(b.raw(), E2 - kE)));
  }
}

template <class R1, int E1, class R2, int E2>
constexpr auto operator-(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  return a + (-b);
}

/// Exact three-way comparison across formats.
template <class R1, int E1, class R2, int E2>
constexpr int compare(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  std::int64_t x = a.raw();
  std::int64_t y = b.raw();
  if constexpr (E1 != E2) {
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
template <class R1, int E1, class R2, int E2>
constexpr bool operator<(Fixed<R1, E1> a, Fixed<R2, E2> b) { return compare(a, b) < 0; }
template <class R1, int E1, class R2, int E2>
constexpr bool operator>(Fixed<R1, E1> a, Fixed<R2, E2> b) { return compare(a, b) > 0; }
template <class R1, int E1, class R2, int E2>
constexpr bool operator<=(Fixed<R1, E1> a, Fixed<R2, E2> b) { return compare(a, b) <= 0; }
template <class R1, int E1, class R2, int E2>
constexpr bool operator>=(Fixed<R1, E1> a, Fixed<R2, E2> b) { return compare(a, b) >= 0; }
template <class R1, int E1, class R2, int E2>
constexpr bool operator==(Fixed<R1, E1> a, Fixed<R2, E2> b) { return compare(a, b) == 0; }
template <class R1, int E1, class R2, int E2>
constexpr bool operator!=(Fixed<R1, E1> a, Fixed<R2, E2> b) { return compare(a, b) != 0; }

/// a / b in T's format, rounded to nearest (ties away). b == 0: T's saturated value with
/// a's sign (0 for 0 / 0), and the status flags overflow and div_by_zero are set.
/// Error bound: 0.5 LSB of T for exact operands.
template <class T, class R1, int E1, class R2, int E2>
constexpr T quotient(Fixed<R1, E1> a, Fixed<R2, E2> b) {
  using RT = typename T::rep_type;
  constexpr int kET = T::kExponent;
  if (b.raw() == 0) {
    detail::flag_div_by_zero();
    return T::from_raw(a.raw() == 0 ? 0 : (a.raw() < 0 ? -T::kRawMax : T::kRawMax));
  }
  // raw_T = round(a.raw * 2^(E1 - E2 - ET) / b.raw)
  constexpr int k = E1 - E2 - kET;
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

template <class R, int E>
constexpr Fixed<R, E> abs(Fixed<R, E> x) { return x.raw() < 0 ? -x : x; }
template <class R, int E>
constexpr bool isfinite(Fixed<R, E> /*x*/) { return true; }  // saturation is flagged instead

// --- sine and cosine ---------------------------------------------------------------------
// Argument: an int32 format in radians with |angle| < 2^(31 + E) (the format's range).
// Result: Q1.30 (Fixed<int32_t, -30>), sin and cos together.
// Method: the angle is taken exactly to Q-60 (int64), reduced to |r| <= pi/4 by at most
// a few subtractions of pi/2 (quadrant n), rounded to Q-30, and sin r, cos r come from
// their Taylor polynomials to r^11 and r^12 (truncation < 1e-11 at pi/4) in Horner form,
// with exact 32x32 -> 64 products rounded back to Q-30 and the 1/k factors as Q-31
// constants. No division. The maximum error is measured over a dense sweep and asserted
// by tests/unit/fixed/fixed_test.cpp (docs/fixed-point.md).
using Trig = Fixed<std::int32_t, -30>;

namespace detail {
inline constexpr std::int64_t kHalfPiQ60 = 1811004864519280711;     // round(pi/2 * 2^60)
inline constexpr std::int64_t kQuarterPiQ60 = 905502432259640355;   // round(pi/4 * 2^60)
// round(2^31 / k) for the Taylor denominators k = (2i)(2i+1) (sin) and (2i-1)(2i) (cos).
inline constexpr std::int64_t kInv2 = 1073741824;
inline constexpr std::int64_t kInv6 = 357913941;
inline constexpr std::int64_t kInv12 = 178956971;
inline constexpr std::int64_t kInv20 = 107374182;
inline constexpr std::int64_t kInv30 = 71582788;
inline constexpr std::int64_t kInv42 = 51130563;
inline constexpr std::int64_t kInv56 = 38347922;
inline constexpr std::int64_t kInv72 = 29826162;
inline constexpr std::int64_t kInv90 = 23860929;
inline constexpr std::int64_t kInv110 = 19522579;
inline constexpr std::int64_t kInv132 = 16268816;
inline constexpr std::int64_t kOneQ30 = std::int64_t{1} << 30;

constexpr std::int64_t mul_q30(std::int64_t a, std::int64_t b) { return shift_right_round(a * b, 30); }
constexpr std::int64_t mul_q31(std::int64_t a, std::int64_t b) { return shift_right_round(a * b, 31); }
/// 1 - (z / k) * t, all Q-30 (|z| <= 0.62, |t| <= 1).
constexpr std::int64_t horner_step(std::int64_t z, std::int64_t inv_k, std::int64_t t) {
  return kOneQ30 - mul_q30(mul_q31(z, inv_k), t);
}
}  // namespace detail

template <class R, int E>
constexpr void sincos(Fixed<R, E> angle, Trig& sin_out, Trig& cos_out) {
  static_assert(std::is_same_v<R, std::int32_t> && E <= 0 && E >= -60, "sincos: a 32-bit angle format");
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
  const std::int64_t r = detail::shift_right_round(x, 30);  // Q-30, |r| <= pi/4
  const std::int64_t z = detail::mul_q30(r, r);
  std::int64_t s = detail::horner_step(z, detail::kInv110, detail::kOneQ30);
  s = detail::horner_step(z, detail::kInv72, s);
  s = detail::horner_step(z, detail::kInv42, s);
  s = detail::horner_step(z, detail::kInv20, s);
  s = detail::horner_step(z, detail::kInv6, s);
  s = detail::mul_q30(r, s);
  std::int64_t c = detail::horner_step(z, detail::kInv132, detail::kOneQ30);
  c = detail::horner_step(z, detail::kInv90, c);
  c = detail::horner_step(z, detail::kInv56, c);
  c = detail::horner_step(z, detail::kInv30, c);
  c = detail::horner_step(z, detail::kInv12, c);
  c = detail::horner_step(z, detail::kInv2, c);
  switch (n & 3) {
    case 0: sin_out = Trig::from_raw(s); cos_out = Trig::from_raw(c); break;
    case 1: sin_out = Trig::from_raw(c); cos_out = Trig::from_raw(-s); break;
    case 2: sin_out = Trig::from_raw(-s); cos_out = Trig::from_raw(-c); break;
    default: sin_out = Trig::from_raw(-c); cos_out = Trig::from_raw(s); break;
  }
}
template <class R, int E>
constexpr Trig sin(Fixed<R, E> angle) {
  Trig s;
  Trig c;
  sincos(angle, s, c);
  return s;
}
template <class R, int E>
constexpr Trig cos(Fixed<R, E> angle) {
  Trig s;
  Trig c;
  sincos(angle, s, c);
  return c;
}

}  // namespace flexarm::fx
