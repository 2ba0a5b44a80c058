// sin and cos for S = float from +, -, * and one float -> int conversion only, so that
// every IEEE-754 platform computes the same bits (with -ffp-contract=off and no excess
// precision: x86-64 SSE, Cortex-M4F FPv4-SP). The C libraries do not: glibc's and newlib's
// sinf/cosf differ in the last bit for some inputs, and that made a Cortex-M4F run of
// Cycle<float> differ from the host's in the torque frames after 129 cycles of the fig7
// trace (docs/cross.md "The whole cycle on two boards"). Method: Cody-Waite reduction by pi/4 in three parts (the
// first with 8 significant bits, so that k * part is exact for k < 2^16), then the minimax
// polynomials of the Cephes sinf/cosf on [-pi/4, pi/4]. Error < 2 ulp against the true
// value for |x| < 8192 (the joint angles are a few rad); larger |x| lose precision (not
// used here).
#pragma once

#include <cstdint>

namespace flexarm::fw::math {

namespace detail {
inline constexpr float kFourOverPi = 1.27323954473516f;
inline constexpr float kDp1 = 0.78515625f;  // pi/4 = kDp1 + kDp2 + kDp3
inline constexpr float kDp2 = 2.4187564849853515625e-4f;
inline constexpr float kDp3 = 3.77489497744594108e-8f;

/// |x| reduced to [-pi/4, pi/4]: r and the octant j (even) of |x|.
inline float reduce(float ax, std::uint32_t& j) {
  j = static_cast<std::uint32_t>(ax * kFourOverPi);  // ax >= 0: truncation = floor
  j = (j + 1U) & ~1U;                                // odd: the next even one
  const float y = static_cast<float>(j);
  return ((ax - y * kDp1) - y * kDp2) - y * kDp3;
}
inline float sin_poly(float r) {
  const float z = r * r;
  return ((-1.9515295891e-4f * z + 8.3321608736e-3f) * z - 1.6666654611e-1f) * z * r + r;
}
inline float cos_poly(float r) {
  const float z = r * r;
  return ((2.443315711809948e-5f * z - 1.388731625493765e-3f) * z + 4.166664568298827e-2f) * z * z - 0.5f * z + 1.0f;
}
}  // namespace detail

inline float sin(float x) {
  const bool neg = x < 0.0f;
  std::uint32_t j = 0;
  const float r = detail::reduce(neg ? -x : x, j);
  const std::uint32_t q = (j >> 1U) & 3U;  // quadrant of |x|
  float y = (q & 1U) != 0U ? detail::cos_poly(r) : detail::sin_poly(r);
  if ((q & 2U) != 0U) y = -y;
  return neg ? -y : y;
}

inline float cos(float x) {
  std::uint32_t j = 0;
  const float r = detail::reduce(x < 0.0f ? -x : x, j);
  const std::uint32_t q = (j >> 1U) & 3U;
  float y = (q & 1U) != 0U ? detail::sin_poly(r) : detail::cos_poly(r);
  if (q == 1U || q == 2U) y = -y;
  return y;
}

/// sin(x) and cos(x) with one reduction: the same bits as sin(x) and cos(x) above (same
/// r, same octant, same polynomials), about half the work.
inline void sincos(float x, float& s, float& c) {
  const bool neg = x < 0.0f;
  std::uint32_t j = 0;
  const float r = detail::reduce(neg ? -x : x, j);
  const std::uint32_t q = (j >> 1U) & 3U;
  const float ps = detail::sin_poly(r);
  const float pc = detail::cos_poly(r);
  float ys = (q & 1U) != 0U ? pc : ps;
  if ((q & 2U) != 0U) ys = -ys;
  s = neg ? -ys : ys;
  float yc = (q & 1U) != 0U ? ps : pc;
  if (q == 1U || q == 2U) yc = -yc;
  c = yc;
}

}  // namespace flexarm::fw::math
