// Named quantities of the controller and their scalar types.
//
// The firmware templates take one parameter S, the scalar *family*:
//   - an arithmetic type (double, float): every quantity has that type;
//   - fw::FixedPoint: every quantity has its own binary fixed-point format,
//     fx::Fixed<int32_t, tag::X::kFixedExp>, chosen from the measured ranges in
//     docs/fixed-point.md ("Range table"; tests/unit/fixed/range_test.cpp re-measures
//     them and fails below 2x headroom);
//   - a host-only instrumented family (tools: Ranged) records every quantity's range.
// Q<S, tag::X> is the type of quantity X in family S; the aliases below (Angle_rad<S>,
// Torque_Nm<S>, ...) carry the unit in the name. The maths converts explicitly at each
// named quantity (Q<S, X>(expr), .template cast<Q<S, X>>()): a no-op in double/float,
// the rounding point in fixed point.
#pragma once

#include <cstdint>
#include <type_traits>

#include "flexarm/fw/fixed.hpp"
#include "flexarm/fw/fixed_eigen.hpp"

namespace flexarm::fw {

/// The fixed-point scalar family (see the format table below).
struct FixedPoint {};

/// Quantity tags: name, unit and fixed-point exponent (value = raw * 2^kFixedExp, int32
/// raw, so the range is +-2^(31 + kFixedExp)). Exponents: docs/fixed-point.md, range table.
namespace tag {
#define FLEXARM_QUANTITY(NAME, UNIT, EXP)       \
  struct NAME {                                 \
    static constexpr const char* kName = #NAME; \
    static constexpr const char* kUnit = UNIT;  \
    static constexpr int kFixedExp = EXP;       \
  };
// --- model ---------------------------------------------------------------------------
FLEXARM_QUANTITY(Angle, "rad", -29)         // joint and absolute link angles
FLEXARM_QUANTITY(Rate, "rad/s", -27)        // joint and absolute link speeds
FLEXARM_QUANTITY(Unit, "1", -30)            // sin, cos, unit vectors, 0/1 selectors
FLEXARM_QUANTITY(Position, "m", -31)        // arm geometry, joint/CoM/tip positions, J_e
FLEXARM_QUANTITY(PointAccel, "m/s^2", -27)  // velocity-product accelerations, Jdot_e qdot
FLEXARM_QUANTITY(Mass, "kg", -28)
FLEXARM_QUANTITY(Area, "m^2", -30)        // J_c^T J_c entries
FLEXARM_QUANTITY(Inertia, "kg m^2", -33)  // H_m, link inertias
FLEXARM_QUANTITY(Coupling, "kg m", -32)   // h_bm, mass moments
FLEXARM_QUANTITY(Force, "N", -26)         // hdot_bm qdot, w_m, base forces
FLEXARM_QUANTITY(Torque, "Nm", -30)       // c_m, tau
FLEXARM_QUANTITY(Kernel, "m^2", -34)      // k = J_e row 0 x row 1
FLEXARM_QUANTITY(DetA, "kg m^3", -37)     // det A, lambda
FLEXARM_QUANTITY(Momentum, "Ns", -30)     // l_m = h_bm qdot
// --- pseudo-inverses -----------------------------------------------------------------
FLEXARM_QUANTITY(Gram, "m^2", -32)       // J J^T
FLEXARM_QUANTITY(GramDet, "m^4", -40)    // det(J J^T)
FLEXARM_QUANTITY(GramInv, "1/m^2", -15)  // (J J^T)^-1
FLEXARM_QUANTITY(Pinv, "1/m", -22)       // J^+ entries, dqdd/d(a_b)
// --- law -----------------------------------------------------------------------------
FLEXARM_QUANTITY(Deflection, "m", -33)            // base deflection x_b
FLEXARM_QUANTITY(BaseVelocity, "m/s", -32)        // base speed v_b
FLEXARM_QUANTITY(BaseAccel, "m/s^2", -27)         // base acceleration a_b
FLEXARM_QUANTITY(TipVelocity, "m/s", -30)         // tip speed (absolute), path speeds
FLEXARM_QUANTITY(TipAccel, "m/s^2", -27)          // vdot_e^r, tip and CoM accelerations
FLEXARM_QUANTITY(ComSpeed, "m/s", -30)            // v_cx, its references
FLEXARM_QUANTITY(JointAccel, "rad/s^2", -24)      // qdd
FLEXARM_QUANTITY(NullCoef, "1/(m^2 s^2)", -15)    // beta (w_m^r - hdot qdot - h_bm J^+ u)
FLEXARM_QUANTITY(NullCoefPerAccel, "1/m^3", -14)  // beta h_bm dqdd/d(a_b)
FLEXARM_QUANTITY(Beta, "1/(kg m^3)", -14)         // beta and its thresholds
FLEXARM_QUANTITY(InvDetA, "1/(kg m^3)", -14)      // 1/det A for the threshold tests: clamped, never saturates (exempt)
FLEXARM_QUANTITY(BetaDen, "kg^2 m^6", -50)        // det A^2 + lambda^2
FLEXARM_QUANTITY(Ratio, "1", -28)                 // gamma, gains without unit
FLEXARM_QUANTITY(Time, "s", -25)                  // t, durations (range 64 s: see docs/fixed-point.md)
FLEXARM_QUANTITY(PathParam, "1", -29)             // s
FLEXARM_QUANTITY(PathRate, "1/s", -25)            // ds/dt
FLEXARM_QUANTITY(PathAccel, "1/s^2", -25)         // d2s/dt2
FLEXARM_QUANTITY(InvTime, "1/s", -24)             // 1/duration
FLEXARM_QUANTITY(QuinticCoef, "1", -23)           // quintic boundary terms v0 d, a0 d^2 and ds/dr
FLEXARM_QUANTITY(QuinticDeriv, "1", -26)          // quintic basis derivatives, smoothstep Horner sums
FLEXARM_QUANTITY(Integer, "1", 0)                 // small integer coefficients
FLEXARM_QUANTITY(InvLength, "1/m", -23)           // 1 / path length
// --- base estimator (Phi, Gamma, L element by element) ------------------------------
FLEXARM_QUANTITY(EstPhi01, "s", -40)     // Phi(0,1) ~ 1e-3
FLEXARM_QUANTITY(EstPhi10, "1/s", -31)   // Phi(1,0) ~ -k_b / H_b dt
FLEXARM_QUANTITY(EstGamma0, "s^2", -50)  // Gamma(0) ~ dt^2 / 2
FLEXARM_QUANTITY(EstGamma1, "s", -40)    // Gamma(1) ~ dt
FLEXARM_QUANTITY(EstGainV, "1/s", -20)   // L(1)
// --- parameters ------------------------------------------------------------------------
FLEXARM_QUANTITY(Gain_1_s, "1/s", -20)          // K_d, k_m, k_l
FLEXARM_QUANTITY(Gain_1_s2, "1/s^2", -12)       // K_p
FLEXARM_QUANTITY(Damping, "Ns/m", -24)          // g_b, d_b
FLEXARM_QUANTITY(Stiffness, "N/m", -21)         // k_b
FLEXARM_QUANTITY(JointDamping, "Nms/rad", -30)  // D_m
FLEXARM_QUANTITY(Count, "1", -16)               // max_entries
#undef FLEXARM_QUANTITY
}  // namespace tag

template <class S, class Tag> struct QuantityType {
  static_assert(std::is_arithmetic_v<S>, "unknown scalar family (specialise QuantityType)");
  using type = S;
};
template <class Tag> struct QuantityType<FixedPoint, Tag> { using type = fx::Fixed<std::int32_t, Tag::kFixedExp>; };

/// The type of quantity Tag in scalar family S.
template <class S, class Tag> using Q = typename QuantityType<S, Tag>::type;

/// What a scalar family changes besides the types.
///  - kFixedArithmetic: fx::Fixed arithmetic (sticky status -> fault, fx::sincos);
///  - kFixedFormulas: the formulas written for fixed point where the double ones lose
///    range or precision there (the normalised quintic). The instrumented host family
///    takes them too, so that it measures the quantities the fixed-point code computes.
template <class S> struct FamilyTraits {
  static constexpr bool kFixedArithmetic = false;
  static constexpr bool kFixedFormulas = false;
};
template <> struct FamilyTraits<FixedPoint> {
  static constexpr bool kFixedArithmetic = true;
  static constexpr bool kFixedFormulas = true;
};
template <class S> inline constexpr bool kIsFixed = FamilyTraits<S>::kFixedArithmetic;
template <class S> inline constexpr bool kFixedFormulas = FamilyTraits<S>::kFixedFormulas;

// Unit-named aliases.
template <class S> using Angle_rad = Q<S, tag::Angle>;
template <class S> using Rate_rad_s = Q<S, tag::Rate>;
template <class S> using Unit_1 = Q<S, tag::Unit>;
template <class S> using Position_m = Q<S, tag::Position>;
template <class S> using PointAccel_m_s2 = Q<S, tag::PointAccel>;
template <class S> using Mass_kg = Q<S, tag::Mass>;
template <class S> using Area_m2 = Q<S, tag::Area>;
template <class S> using Inertia_kgm2 = Q<S, tag::Inertia>;
template <class S> using Coupling_kgm = Q<S, tag::Coupling>;
template <class S> using Force_N = Q<S, tag::Force>;
template <class S> using Torque_Nm = Q<S, tag::Torque>;
template <class S> using Kernel_m2 = Q<S, tag::Kernel>;
template <class S> using DetA_kgm3 = Q<S, tag::DetA>;
template <class S> using Momentum_Ns = Q<S, tag::Momentum>;
template <class S> using Gram_m2 = Q<S, tag::Gram>;
template <class S> using GramDet_m4 = Q<S, tag::GramDet>;
template <class S> using GramInv_1_m2 = Q<S, tag::GramInv>;
template <class S> using Pinv_1_m = Q<S, tag::Pinv>;
template <class S> using Deflection_m = Q<S, tag::Deflection>;
template <class S> using BaseVelocity_m_s = Q<S, tag::BaseVelocity>;
template <class S> using BaseAccel_m_s2 = Q<S, tag::BaseAccel>;
template <class S> using TipVelocity_m_s = Q<S, tag::TipVelocity>;
template <class S> using TipAccel_m_s2 = Q<S, tag::TipAccel>;
template <class S> using ComSpeed_m_s = Q<S, tag::ComSpeed>;
template <class S> using JointAccel_rad_s2 = Q<S, tag::JointAccel>;
template <class S> using NullCoef = Q<S, tag::NullCoef>;
template <class S> using NullCoefPerAccel = Q<S, tag::NullCoefPerAccel>;
template <class S> using Beta_inv_kgm3 = Q<S, tag::Beta>;
template <class S> using InvDetA_inv_kgm3 = Q<S, tag::InvDetA>;
template <class S> using BetaDen = Q<S, tag::BetaDen>;
template <class S> using Ratio_1 = Q<S, tag::Ratio>;
template <class S> using Time_s = Q<S, tag::Time>;
template <class S> using PathParam_1 = Q<S, tag::PathParam>;
template <class S> using PathRate_1_s = Q<S, tag::PathRate>;
template <class S> using PathAccel_1_s2 = Q<S, tag::PathAccel>;
template <class S> using InvTime_1_s = Q<S, tag::InvTime>;
template <class S> using QuinticCoef_1 = Q<S, tag::QuinticCoef>;
template <class S> using QuinticDeriv_1 = Q<S, tag::QuinticDeriv>;
template <class S> using InvLength_1_m = Q<S, tag::InvLength>;
template <class S> using Gain_1_s = Q<S, tag::Gain_1_s>;
template <class S> using Gain_1_s2 = Q<S, tag::Gain_1_s2>;
template <class S> using Damping_Ns_m = Q<S, tag::Damping>;
template <class S> using Stiffness_N_m = Q<S, tag::Stiffness>;
template <class S> using JointDamping_Nms_rad = Q<S, tag::JointDamping>;
template <class S> using Count_1 = Q<S, tag::Count>;
template <class S> using EstPhi01_s = Q<S, tag::EstPhi01>;
template <class S> using EstPhi10_1_s = Q<S, tag::EstPhi10>;
template <class S> using EstGamma0_s2 = Q<S, tag::EstGamma0>;
template <class S> using EstGamma1_s = Q<S, tag::EstGamma1>;
template <class S> using EstGainV_1_s = Q<S, tag::EstGainV>;

/// a / b as quantity T: plain division for double/float, fx::quotient for fixed point.
template <class T, class A, class B> constexpr T quotient(A a, B b) {
  if constexpr (fx::is_fixed_v<T>) {
    return fx::quotient<T>(a, b);
  } else {
    return T(a / b);
  }
}

}  // namespace flexarm::fw
