// Fixed-size Eigen aliases and scalar helpers shared by the firmware core.
// The scalar S is a template parameter everywhere (double, float; fixed point later):
// only +, -, *, /, comparisons, abs, isfinite, sin and cos are used, each found by ADL through
// the fw::math wrappers below so a fixed-point type can supply its own.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross(): declared in Core, defined here
#include <cmath>

#include "flexarm/fw/float_trig.hpp"  // math::sin/cos(float): the same bits on every platform

/// [[gnu::flatten]] on the two big per-cycle functions (compute_model, control_step): every
/// helper inlined into them, which is what pays on the boards (docs/cross.md "q9m3": M3
/// estimate + law at most 8688 -> 7128). Left out under AddressSanitizer (the ASan+UBSan
/// test tree): there, flattening them into every instrumented instantiation made single
/// host translation units (tools/simlib/src/replay.cpp) compile for more than 15 minutes.
/// Inlining does not change results (no FP contraction: -ffp-contract=off on the boards,
/// no FMA on the x86-64 baseline), so both builds compute the same bits.
#if defined(__SANITIZE_ADDRESS__)
#define FLEXARM_FLATTEN
#else
#define FLEXARM_FLATTEN [[gnu::flatten]]
#endif

namespace flexarm::fw {

/// Joints of the arm. The maths needs exactly three: the null-space kernel of J_e (2x3)
/// is the cross product of its two rows (compute_model in model.hpp, where a
/// static_assert checks it), and Vec3/Mat3 below are the joint-space vectors and matrices.
/// The bus has one drive per joint (fw/cycle_bus.hpp checks the node table against it).
inline constexpr int kJoints = 3;

template <class S> using Vec2 = Eigen::Matrix<S, 2, 1>;
template <class S> using Vec3 = Eigen::Matrix<S, 3, 1>;
template <class S> using Row3 = Eigen::Matrix<S, 1, 3>;
template <class S> using Mat2 = Eigen::Matrix<S, 2, 2>;
template <class S> using Mat3 = Eigen::Matrix<S, 3, 3>;
template <class S> using Mat23 = Eigen::Matrix<S, 2, 3>;
template <class S> using Mat32 = Eigen::Matrix<S, 3, 2>;

namespace math {
// float: float_trig.hpp (non-templates, preferred); double: the C library's (the HIL
// trace and the simulator's results were computed with glibc's).
template <class S> auto sin(S x) {
  using std::sin;
  return sin(x);
}
template <class S> auto cos(S x) {
  using std::cos;
  return cos(x);
}
template <class S> S abs(S x) { return x < S(0) ? -x : x; }
/// float and double: the FPU's absolute value (one vabs.f32 on the M4F, no compare and
/// branch). It differs from the template above only in the sign of a zero or a NaN
/// (fabs(-0) = +0, the template returns -0): every caller only compares the result
/// (c < abs(x), abs(x) > c, abs(a) < abs(b)), where -0 == +0 and a NaN compares false
/// either way, so the results are the same bits (tests/unit/model/model_test.cpp, MathAbs...).
inline float abs(float x) { return std::fabs(x); }
inline double abs(double x) { return std::fabs(x); }
template <class S> bool isfinite(S x) {
  using std::isfinite;
  return isfinite(x);
}
}  // namespace math

}  // namespace flexarm::fw
