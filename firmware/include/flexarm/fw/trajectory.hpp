// Path and time scaling (paper Sec. IV.C): a straight line parallel to x heading in -x,
// a fifth-order time scaling s(t) with zero boundary rates, the reparameterisation
// s = s(x_ex) inside the singularity neighbourhood and the quintic re-plan from the
// nonzero state at exit to the stationary end.
#pragma once

#include "flexarm/fw/types.hpp"

namespace flexarm::fw {

/// Path parameter and its first two time derivatives.
template <class S>
struct PathPoint {
  S s = S(0);
  S sd_1_s = S(0);
  S sdd_1_s2 = S(0);
};

/// s(t) = sum c_i tau^i, tau = t - t0, valid on [t0, t0 + duration]; held outside.
template <class S>
struct Quintic {
  S t0_s = S(0);
  S duration_s = S(1);
  S c[6] = {S(0), S(0), S(0), S(0), S(0), S(0)};
};

/// Quintic from (s0, v0, a0) at t0 to (s1, 0, 0) at t0 + duration.
template <class S>
constexpr Quintic<S> quintic_to_rest(S t0_s, S duration_s, S s0, S v0, S a0, S s1) {
  Quintic<S> q{};
  q.t0_s = t0_s;
  q.duration_s = duration_s;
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
  return q;
}

template <class S>
constexpr PathPoint<S> evaluate(const Quintic<S>& q, S t_s) {
  S tau = t_s - q.t0_s;
  if (tau < S(0)) tau = S(0);
  const bool after = q.duration_s < tau;
  if (after) tau = q.duration_s;
  const S* c = q.c;
  PathPoint<S> p{};
  p.s = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))));
  if (!after) {
    p.sd_1_s = c[1] + tau * (S(2) * c[2] + tau * (S(3) * c[3] + tau * (S(4) * c[4] + tau * S(5) * c[5])));
    p.sdd_1_s2 = S(2) * c[2] + tau * (S(6) * c[3] + tau * (S(12) * c[4] + tau * S(20) * c[5]));
  }
  return p;
}

/// The desired path: x_e^d(s) = start + s * length * direction (direction = -x).
template <class S>
struct LinePath {
  Vec2<S> start_m = Vec2<S>::Zero();
  S length_m = S(0.028);
  Vec2<S> direction = Vec2<S>(S(-1), S(0));
};

/// Tip position, speed and acceleration on the path for a given path point.
template <class S>
struct TipTarget {
  Vec2<S> x_m;
  Vec2<S> v_m_s;
  Vec2<S> a_m_s2;
};

template <class S>
TipTarget<S> tip_target(const LinePath<S>& path, const PathPoint<S>& p) {
  const Vec2<S> u = path.length_m * path.direction;
  return {path.start_m + p.s * u, p.sd_1_s * u, p.sdd_1_s2 * u};
}

/// Reparameterisation s = s(x_ex): project a tip state onto the path.
template <class S>
PathPoint<S> project_onto_path(const LinePath<S>& path, const Vec2<S>& x_m, const Vec2<S>& v_m_s,
                               const Vec2<S>& a_m_s2) {
  const S inv_l = S(1) / path.length_m;
  return {path.direction.dot(x_m - path.start_m) * inv_l, path.direction.dot(v_m_s) * inv_l,
          path.direction.dot(a_m_s2) * inv_l};
}

/// Quintic smoothstep sigma(r) = 10 r^3 - 15 r^4 + 6 r^5 on [0, 1] and its derivative.
template <class S>
constexpr void smoothstep5(S r, S& sigma, S& dsigma) {
  if (r <= S(0)) { sigma = S(0); dsigma = S(0); return; }
  if (S(1) <= r) { sigma = S(1); dsigma = S(0); return; }
  const S r2 = r * r;
  sigma = r2 * r * (S(10) + r * (S(-15) + r * S(6)));
  dsigma = r2 * (S(30) + r * (S(-60) + r * S(30)));
}

/// A smooth speed ramp from `from` at t0 to `to` at t0 + duration (held after).
template <class S>
struct SpeedRamp {
  S t0_s = S(0);
  S duration_s = S(0);
  S from_m_s = S(0);
  S to_m_s = S(0);
};

/// Speed and its rate on the ramp; a zero duration is a step at t0.
template <class S>
constexpr void evaluate(const SpeedRamp<S>& r, S t_s, S& v_m_s, S& a_m_s2) {
  if (!(S(0) < r.duration_s)) {
    v_m_s = t_s < r.t0_s ? r.from_m_s : r.to_m_s;
    a_m_s2 = S(0);
    return;
  }
  S sig = S(0);
  S dsig = S(0);
  smoothstep5((t_s - r.t0_s) / r.duration_s, sig, dsig);
  v_m_s = r.from_m_s + (r.to_m_s - r.from_m_s) * sig;
  a_m_s2 = (r.to_m_s - r.from_m_s) * dsig / r.duration_s;
}

}  // namespace flexarm::fw
