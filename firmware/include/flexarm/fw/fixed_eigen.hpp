// Eigen support for fx::Fixed: NumTraits, and ScalarBinaryOpTraits so that products and
// sums of matrices in different formats have the result type of the scalar operation
// (an exact int64 intermediate). Assigning such an expression to a matrix of a stored
// format needs an explicit .cast<>() (Eigen's rule for mixed scalar types), which is
// where the rounding to the named quantity happens.
#pragma once

#include <Eigen/Core>

#include "flexarm/fw/fixed.hpp"

namespace Eigen {

template <class R, int E> struct NumTraits<flexarm::fx::Fixed<R, E>> : GenericNumTraits<flexarm::fx::Fixed<R, E>> {
  using F = flexarm::fx::Fixed<R, E>;
  using Real = F;
  using NonInteger = F;
  using Nested = F;
  using Literal = F;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 0,  // trivially default-constructible, like float
    ReadCost = 1,
    AddCost = 2,
    MulCost = 4,
  };
  static inline F epsilon() { return F::lsb(); }
  static inline F dummy_precision() { return F::lsb(); }
  static inline F highest() { return F::max(); }
  static inline F lowest() { return -F::max(); }
  static inline int digits10() { return 9; }
};

namespace internal {
template <class A, class B> using fx_product_t = decltype(std::declval<A>() * std::declval<B>());
template <class A, class B> using fx_sum_t = decltype(std::declval<A>() + std::declval<B>());
}  // namespace internal

// One specialisation per (operation, same format) and (operation, mixed formats): the
// same-format ones are more specialised than Eigen's ScalarBinaryOpTraits<T, T, Op>.
#define FLEXARM_FX_BINARY_TRAITS(OP, RESULT)                                                          \
  template <class R, int E>                                                                           \
  struct ScalarBinaryOpTraits<flexarm::fx::Fixed<R, E>, flexarm::fx::Fixed<R, E>,                     \
                              internal::OP<flexarm::fx::Fixed<R, E>, flexarm::fx::Fixed<R, E>>> {     \
    using ReturnType = internal::RESULT<flexarm::fx::Fixed<R, E>, flexarm::fx::Fixed<R, E>>;          \
  };                                                                                                  \
  template <class R1, int E1, class R2, int E2>                                                       \
  struct ScalarBinaryOpTraits<flexarm::fx::Fixed<R1, E1>, flexarm::fx::Fixed<R2, E2>,                 \
                              internal::OP<flexarm::fx::Fixed<R1, E1>, flexarm::fx::Fixed<R2, E2>>> { \
    using ReturnType = internal::RESULT<flexarm::fx::Fixed<R1, E1>, flexarm::fx::Fixed<R2, E2>>;      \
  };
FLEXARM_FX_BINARY_TRAITS(scalar_product_op, fx_product_t)
FLEXARM_FX_BINARY_TRAITS(scalar_conj_product_op, fx_product_t)
FLEXARM_FX_BINARY_TRAITS(scalar_sum_op, fx_sum_t)
FLEXARM_FX_BINARY_TRAITS(scalar_difference_op, fx_sum_t)
#undef FLEXARM_FX_BINARY_TRAITS

namespace internal {
// Eigen treats a same-type conj_helper as a packet helper returning that type; a product
// of two equal formats is a 64-bit intermediate instead.
template <class R, int E, bool ConjLhs, bool ConjRhs>
struct conj_helper<flexarm::fx::Fixed<R, E>, flexarm::fx::Fixed<R, E>, ConjLhs, ConjRhs> {
  using F = flexarm::fx::Fixed<R, E>;
  using ResultType = fx_product_t<F, F>;
  ResultType pmadd(const F& x, const F& y, const ResultType& c) const { return ResultType(x * y + c); }
  ResultType pmul(const F& x, const F& y) const { return x * y; }
};
}  // namespace internal

}  // namespace Eigen
