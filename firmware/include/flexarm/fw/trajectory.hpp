// Path and time scaling (paper Sec. IV.C): a straight line parallel to x heading in -x,
// a fifth-order time scaling s(t) with zero boundary rates, the reparameterisation
// s = s(x_ex) inside the singularity neighbourhood and the quintic re-plan from the
// nonzero state at exit to the stationary end.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "flexarm/fw/quantity.hpp"
#include "flexarm/fw/types.hpp"

namespace flexarm::fw {

/// Path parameter and its first two time derivatives.
template <class S> struct PathPoint {
  PathParam_1<S> s = PathParam_1<S>(0);
  PathRate_1_s<S> sd_1_s = PathRate_1_s<S>(0);
  PathAccel_1_s2<S> sdd_1_s2 = PathAccel_1_s2<S>(0);
};

/// s(t) on [t0, t0 + duration]; held outside.
///  - double, float: s = sum c_i tau^i, tau = t - t0 (c_i in 1/s^i).
///  - fixed point: with r = tau / duration in [0, 1] and the plan's boundary values,
///      s = s0 + h sigma(r) + V phi1(r) + A phi2(r),  h = s1 - s0, V = v0 d, A = a0 d^2,
///    sigma = 10r^3 - 15r^4 + 6r^5, phi1 = r - 6r^3 + 8r^4 - 3r^5,
///    phi2 = (r^2 - 3r^3 + 3r^4 - r^5) / 2 (the same quintic). The basis polynomials
///    have integer (or half-integer) coefficients and are evaluated exactly from the
///    powers of r in Q1.30; the boundary values, which need range (V, A reach ~80 on the
///    sweep), only scale bounded basis functions. The monomial form would need c_5
///    (~1e-4 1/s^5) and tau^5 (9^5) in one 32-bit format, and even normalised its
///    coefficients need range 160 and resolution 3e-8 at once (docs/fixed-point.md,
///    "Where precision is lost").
template <class S> struct Quintic {
  Time_s<S> t0_s = Time_s<S>(0);
  Time_s<S> duration_s = Time_s<S>(1);
  std::array<QuinticCoef_1<S>, 6> c{QuinticCoef_1<S>(0), QuinticCoef_1<S>(0), QuinticCoef_1<S>(0),
                                    QuinticCoef_1<S>(0), QuinticCoef_1<S>(0), QuinticCoef_1<S>(0)};  ///< double, float
  // Fixed point (kFixedFormulas):
  PathParam_1<S> s0 = PathParam_1<S>(0);
  PathParam_1<S> h = PathParam_1<S>(0);          ///< s1 - s0
  QuinticCoef_1<S> v0_d = QuinticCoef_1<S>(0);   ///< v0 duration
  QuinticCoef_1<S> a0_d2 = QuinticCoef_1<S>(0);  ///< a0 duration^2
  InvTime_1_s<S> inv_duration_1_s = InvTime_1_s<S>(1);
};

/// Quintic from (s0, v0, a0) at t0 to (s1, 0, 0) at t0 + duration.
template <class S>
constexpr Quintic<S> quintic_to_rest(Time_s<S> t0_s, Time_s<S> duration_s, PathParam_1<S> s0, PathRate_1_s<S> v0,
                                     PathAccel_1_s2<S> a0, PathParam_1<S> s1) {
  Quintic<S> q{};
  q.t0_s = t0_s;
  q.duration_s = duration_s;
  if constexpr (kFixedFormulas<S>) {
    using QC = QuinticCoef_1<S>;
    const Time_s<S> d = duration_s;
    q.inv_duration_1_s = quotient<InvTime_1_s<S>>(Time_s<S>(1), d);
    q.s0 = s0;
    q.h = PathParam_1<S>(s1 - s0);
    q.v0_d = QC(v0 * d);
    q.a0_d2 = QC(PathRate_1_s<S>(a0 * d) * d);
  } else {
    const S d = duration_s;
    const S d2 = d * d;
    const S d3 = d2 * d;
    const S d4 = d3 * d;
    const S d5 = d4 * d;
    const S h = s1 - s0;
    q.c[0] = s0;
    q.c[1] = v0;
    q.c[2] = a0 / S(2);
    q.c[3] = (S(20) * h - (S(12) * v0) * d - (S(3) * a0) * d2) / (S(2) * d3);
    q.c[4] = (S(-30) * h + (S(16) * v0) * d + (S(3) * a0) * d2) / (S(2) * d4);
    q.c[5] = (S(12) * h - (S(6) * v0) * d - a0 * d2) / (S(2) * d5);
  }
  return q;
}

namespace detail {
/// k1 r + k2 r^2 + ... + k5 r^5 (+ k0) from the powers of r, as an exact sum of integer
/// multiples, converted once to T. The half-integer coefficients of phi2 come in doubled
/// and the result is halved by a wider target exponent (half = true).
/// Always inlined: with the coefficients known, I(k) folds to a constant and the halving
/// to a shift (out of line: a run-time conversion per coefficient and a 64-bit division,
/// docs/cross.md).
template <class S, class T>
[[gnu::always_inline]] constexpr T basis(const std::array<Unit_1<S>, 6>& rp, int k0, int k1, int k2, int k3, int k4,
                                         int k5, bool half) {
  using I = Q<S, tag::Integer>;
  if constexpr (kIsFixed<S>) {
    // The same exact sum on the raw values, without the saturation tests of the int64
    // Fixed sums: |k| <= 180 and 0 <= rp <= 2^30, so every partial sum is below 2^41.
    using U = Unit_1<S>;
    const auto t = [&](int k, std::size_t i) { return std::int64_t{k} * rp[i].raw(); };
    const std::int64_t raw = ((((t(k1, 1) + t(k2, 2)) + t(k3, 3)) + t(k4, 4)) + t(k5, 5)) + t(k0, 0);
    const T sum = T(fx::Fixed<std::int64_t, U::kExponent>::from_raw_exact(raw));
    if (!half) return sum;
    return quotient<T>(sum, I(2));
  } else {
    const auto sum =
        ((((I(k1) * rp[1] + I(k2) * rp[2]) + I(k3) * rp[3]) + I(k4) * rp[4]) + I(k5) * rp[5]) + I(k0) * rp[0];
    if (!half) return T(sum);
    return quotient<T>(T(sum), I(2));
  }
}
}  // namespace detail

template <class S> constexpr PathPoint<S> evaluate(const Quintic<S>& q, Time_s<S> t_s) {
  PathPoint<S> p{};
  if constexpr (kFixedFormulas<S>) {
    using U = Unit_1<S>;
    using B = QuinticDeriv_1<S>;
    using PP = PathParam_1<S>;
    const Time_s<S> tau = Time_s<S>(t_s - q.t0_s);
    const bool after = q.duration_s < tau;
    U r = after ? U(1) : U(tau * q.inv_duration_1_s);  // r in [0, 1]: Q1.30
    if (r < U(0)) r = U(0);
    if (U(1) < r) r = U(1);
    std::array<U, 6> rp{U(1), r, U(0), U(0), U(0), U(0)};
    for (std::size_t i = 2; i < 6; ++i) rp[i] = U(rp[i - 1] * r);
    const U sigma = detail::basis<S, U>(rp, 0, 0, 0, 10, -15, 6, false);
    const U phi1 = detail::basis<S, U>(rp, 0, 1, 0, -6, 8, -3, false);
    const U phi2 = detail::basis<S, U>(rp, 0, 0, 1, -3, 3, -1, true);
    p.s = PP(PP(PP(q.s0 + PP(q.h * sigma)) + PP(q.v0_d * phi1)) + PP(q.a0_d2 * phi2));
    if (!after) {
      // d/dr and d2/dr2 of the basis: (30, -60, 30) r^2.., (1, 0, -18, 32, -15), (2, -9, 12, -5) / 2;
      // (60, -180, 120) r.., (-36, 96, -60) r.., (2, -18, 36, -20) / 2.
      const B ds1 = detail::basis<S, B>(rp, 0, 0, 30, -60, 30, 0, false);
      const B dp1 = detail::basis<S, B>(rp, 1, 0, -18, 32, -15, 0, false);
      const B dp2 = detail::basis<S, B>(rp, 0, 2, -9, 12, -5, 0, true);
      const B dds1 = detail::basis<S, B>(rp, 0, 60, -180, 120, 0, 0, false);
      const B ddp1 = detail::basis<S, B>(rp, 0, -36, 96, -60, 0, 0, false);
      const B ddp2 = detail::basis<S, B>(rp, 2, -18, 36, -20, 0, 0, true);
      using QC = QuinticCoef_1<S>;
      const QC dsdr = QC(QC(QC(q.h * ds1) + QC(q.v0_d * dp1)) + QC(q.a0_d2 * dp2));
      const QC d2sdr2 = QC(QC(QC(q.h * dds1) + QC(q.v0_d * ddp1)) + QC(q.a0_d2 * ddp2));
      p.sd_1_s = PathRate_1_s<S>(q.inv_duration_1_s * dsdr);
      p.sdd_1_s2 = PathAccel_1_s2<S>(q.inv_duration_1_s * PathAccel_1_s2<S>(q.inv_duration_1_s * d2sdr2));
    }
  } else {
    const auto& c = q.c;
    S tau = t_s - q.t0_s;
    if (tau < S(0)) tau = S(0);
    const bool after = q.duration_s < tau;
    if (after) tau = q.duration_s;
    p.s = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))));
    if (!after) {
      p.sd_1_s = c[1] + tau * (S(2) * c[2] + tau * (S(3) * c[3] + tau * (S(4) * c[4] + tau * S(5) * c[5])));
      p.sdd_1_s2 = S(2) * c[2] + tau * (S(6) * c[3] + tau * (S(12) * c[4] + tau * S(20) * c[5]));
    }
  }
  return p;
}

/// The desired path: x_e^d(s) = start + s * length * direction (direction = -x).
template <class S> struct LinePath {
  Vec2<Position_m<S>> start_m = Vec2<Position_m<S>>::Zero();
  Position_m<S> length_m = Position_m<S>(0.028);
  Vec2<Unit_1<S>> direction = Vec2<Unit_1<S>>(Unit_1<S>(-1), Unit_1<S>(0));
};

/// Tip position, speed and acceleration on the path for a given path point.
template <class S> struct TipTarget {
  Vec2<Position_m<S>> x_m;
  Vec2<TipVelocity_m_s<S>> v_m_s;
  Vec2<TipAccel_m_s2<S>> a_m_s2;
};

template <class S> TipTarget<S> tip_target(const LinePath<S>& path, const PathPoint<S>& p) {
  const Vec2<Position_m<S>> u = (path.length_m * path.direction).template cast<Position_m<S>>();
  return {(path.start_m + p.s * u).template cast<Position_m<S>>(), (p.sd_1_s * u).template cast<TipVelocity_m_s<S>>(),
          (p.sdd_1_s2 * u).template cast<TipAccel_m_s2<S>>()};
}

/// Reparameterisation s = s(x_ex): project a tip state onto the path.
template <class S>
PathPoint<S> project_onto_path(const LinePath<S>& path, const Vec2<Position_m<S>>& x_m,
                               const Vec2<TipVelocity_m_s<S>>& v_m_s, const Vec2<TipAccel_m_s2<S>>& a_m_s2) {
  const InvLength_1_m<S> inv_l = quotient<InvLength_1_m<S>>(Unit_1<S>(1), path.length_m);
  const Vec2<Position_m<S>> dx = x_m - path.start_m;
  return {PathParam_1<S>(Position_m<S>(path.direction.dot(dx)) * inv_l),
          PathRate_1_s<S>(TipVelocity_m_s<S>(path.direction.dot(v_m_s)) * inv_l),
          PathAccel_1_s2<S>(TipAccel_m_s2<S>(path.direction.dot(a_m_s2)) * inv_l)};
}

/// Quintic smoothstep sigma(r) = 10 r^3 - 15 r^4 + 6 r^5 on [0, 1] and its derivative.
template <class S> constexpr void smoothstep5(Ratio_1<S> r, Ratio_1<S>& sigma, Ratio_1<S>& dsigma) {
  using R = Ratio_1<S>;
  if (r <= R(0)) {
    sigma = R(0);
    dsigma = R(0);
    return;
  }
  if (R(1) <= r) {
    sigma = R(1);
    dsigma = R(0);
    return;
  }
  if constexpr (kFixedFormulas<S>) {
    using U = Unit_1<S>;
    std::array<U, 6> rp{U(1), U(r), U(0), U(0), U(0), U(0)};
    for (std::size_t i = 2; i < 6; ++i) rp[i] = U(rp[i - 1] * rp[1]);
    sigma = detail::basis<S, R>(rp, 0, 0, 0, 10, -15, 6, false);
    dsigma = detail::basis<S, R>(rp, 0, 0, 30, -60, 30, 0, false);
  } else {
    const R r2 = R(r * r);
    sigma = R(R(r2 * r) * (R(10) + r * (R(-15) + r * R(6))));
    dsigma = R(r2 * (R(30) + r * (R(-60) + r * R(30))));
  }
}

/// A smooth speed ramp from `from` at t0 to `to` at t0 + duration (held after).
template <class S> struct SpeedRamp {
  Time_s<S> t0_s = Time_s<S>(0);
  Time_s<S> duration_s = Time_s<S>(0);
  ComSpeed_m_s<S> from_m_s = ComSpeed_m_s<S>(0);
  ComSpeed_m_s<S> to_m_s = ComSpeed_m_s<S>(0);
};

/// Speed and its rate on the ramp; a zero duration is a step at t0.
template <class S>
constexpr void evaluate(const SpeedRamp<S>& r, Time_s<S> t_s, ComSpeed_m_s<S>& v_m_s, TipAccel_m_s2<S>& a_m_s2) {
  using V = ComSpeed_m_s<S>;
  if (!(Time_s<S>(0) < r.duration_s)) {
    v_m_s = t_s < r.t0_s ? r.from_m_s : r.to_m_s;
    a_m_s2 = TipAccel_m_s2<S>(0);
    return;
  }
  Ratio_1<S> sig = Ratio_1<S>(0);
  Ratio_1<S> dsig = Ratio_1<S>(0);
  if constexpr (kFixedFormulas<S>) {
    // Past the end the ratio (t - t0) / duration grows without bound: held, not divided.
    if (r.duration_s <= Time_s<S>(t_s - r.t0_s)) {
      v_m_s = r.to_m_s;
      a_m_s2 = TipAccel_m_s2<S>(0);
      return;
    }
  }
  smoothstep5<S>(quotient<Ratio_1<S>>(Time_s<S>(t_s - r.t0_s), r.duration_s), sig, dsig);
  const V dv = V(r.to_m_s - r.from_m_s);
  v_m_s = V(r.from_m_s + dv * sig);
  a_m_s2 = quotient<TipAccel_m_s2<S>>(TipAccel_m_s2<S>(dv * dsig), r.duration_s);
}

}  // namespace flexarm::fw
