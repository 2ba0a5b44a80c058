// Ranged: the instrumented scalar family that sizes the fixed-point formats.
//
// fw::RangedDouble is a scalar family (quantity.hpp) whose quantity X is Ranged<X>: a
// double that records, at every conversion to X, the value's min, max, smallest nonzero
// magnitude and a log2 histogram of magnitudes. It follows the fixed-point structure
// exactly: products and mixed sums are plain doubles (the fixed-point code's exact int64
// intermediates), a sum of two values of the same quantity stays that quantity (the
// fixed-point code keeps it in the 32-bit format, where it can saturate), and it takes the
// fixed-point formulas (kFixedFormulas). So the recorded ranges are the ranges of the
// values that must fit each Q format. Host only (tools/, tests/).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "flexarm/fw/quantity.hpp"

namespace flexarm::fw {
struct RangedDouble {};
}  // namespace flexarm::fw

namespace flexarm::sim {

/// Recorded range of one quantity.
struct RangeStats {
  static constexpr int kLog2Min = -140;
  static constexpr int kBins = 200;  ///< floor(log2 |v|) in [kLog2Min, kLog2Min + kBins)
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  double min_abs_nonzero = std::numeric_limits<double>::infinity();
  std::uint64_t count = 0;
  std::uint64_t zeros = 0;
  std::array<std::uint64_t, kBins> log2_hist{};

  void record(double v) {
    ++count;
    if (v < min) min = v;
    if (v > max) max = v;
    const double a = std::fabs(v);
    if (a == 0.0) {
      ++zeros;
      return;
    }
    if (a < min_abs_nonzero) min_abs_nonzero = a;
    int b = std::ilogb(a) - kLog2Min;
    if (b < 0) b = 0;
    if (b >= kBins) b = kBins - 1;
    ++log2_hist[static_cast<std::size_t>(b)];
  }
  [[nodiscard]] double max_abs() const { return std::fmax(std::fabs(min), std::fabs(max)); }
  /// The magnitude below which the given fraction of the nonzero values lie (bin floor).
  [[nodiscard]] double percentile_abs(double fraction) const {
    const std::uint64_t nonzero = count - zeros;
    if (nonzero == 0) return 0.0;
    const auto target = static_cast<std::uint64_t>(fraction * static_cast<double>(nonzero));
    std::uint64_t acc = 0;
    for (int b = 0; b < kBins; ++b) {
      acc += log2_hist[static_cast<std::size_t>(b)];
      if (acc > target) return std::ldexp(1.0, b + kLog2Min);
    }
    return max_abs();
  }
  void merge(const RangeStats& o) {
    count += o.count;
    zeros += o.zeros;
    min = std::fmin(min, o.min);
    max = std::fmax(max, o.max);
    min_abs_nonzero = std::fmin(min_abs_nonzero, o.min_abs_nonzero);
    for (std::size_t i = 0; i < log2_hist.size(); ++i) log2_hist[i] += o.log2_hist[i];
  }
};

struct RangeEntry {
  const char* name;
  const char* unit;
  int fixed_exp;
  RangeStats* stats;
};

/// Every quantity recorded so far (registered at its first use).
inline std::vector<RangeEntry>& range_registry() {
  static std::vector<RangeEntry> r;
  return r;
}
inline void reset_ranges() {
  for (RangeEntry& e : range_registry()) *e.stats = RangeStats{};
}

template <class Tag> RangeStats& range_of() {
  static RangeStats s;
  static const bool registered = [] {
    range_registry().push_back({Tag::kName, Tag::kUnit, Tag::kFixedExp, &s});
    return true;
  }();
  (void)registered;
  return s;
}

template <class Tag> class Ranged {
 public:
  Ranged() = default;
  explicit Ranged(double v) : v_(v) { range_of<Tag>().record(v); }
  template <class Other> explicit Ranged(Ranged<Other> o) : Ranged(static_cast<double>(o)) {}
  operator double() const { return v_; }  // NOLINT(google-explicit-constructor): products are doubles

  friend Ranged operator+(Ranged a, Ranged b) { return Ranged(a.v_ + b.v_); }
  friend Ranged operator-(Ranged a, Ranged b) { return Ranged(a.v_ - b.v_); }
  Ranged operator-() const { return Ranged(-v_); }
  Ranged& operator+=(Ranged o) { return *this = *this + o; }
  Ranged& operator-=(Ranged o) { return *this = *this - o; }

 private:
  double v_ = 0.0;
};

}  // namespace flexarm::sim

namespace flexarm::fw {
template <class Tag> struct QuantityType<RangedDouble, Tag> { using type = sim::Ranged<Tag>; };
template <> struct FamilyTraits<RangedDouble> {
  static constexpr bool kFixedArithmetic = false;
  static constexpr bool kFixedFormulas = true;
};
}  // namespace flexarm::fw

namespace Eigen {
template <class Tag> struct NumTraits<flexarm::sim::Ranged<Tag>> : NumTraits<double> {
  using Real = flexarm::sim::Ranged<Tag>;
  using NonInteger = Real;
  using Nested = Real;
  using Literal = Real;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1,
    AddCost = 1,
    MulCost = 1
  };
  static inline Real epsilon() { return Real(NumTraits<double>::epsilon()); }
  static inline Real dummy_precision() { return Real(NumTraits<double>::dummy_precision()); }
  static inline Real highest() { return Real(NumTraits<double>::highest()); }
  static inline Real lowest() { return Real(NumTraits<double>::lowest()); }
};
#define FLEXARM_RANGED_BINARY_TRAITS(OP)                                                          \
  template <class T>                                                                              \
  struct ScalarBinaryOpTraits<flexarm::sim::Ranged<T>, flexarm::sim::Ranged<T>,                   \
                              internal::OP<flexarm::sim::Ranged<T>, flexarm::sim::Ranged<T>>> {   \
    using ReturnType = double;                                                                    \
  };                                                                                              \
  template <class T1, class T2>                                                                   \
  struct ScalarBinaryOpTraits<flexarm::sim::Ranged<T1>, flexarm::sim::Ranged<T2>,                 \
                              internal::OP<flexarm::sim::Ranged<T1>, flexarm::sim::Ranged<T2>>> { \
    using ReturnType = double;                                                                    \
  };
FLEXARM_RANGED_BINARY_TRAITS(scalar_product_op)
FLEXARM_RANGED_BINARY_TRAITS(scalar_conj_product_op)
#undef FLEXARM_RANGED_BINARY_TRAITS
// Mixed sums are doubles; same-quantity sums stay Ranged<T> (Eigen's default).
template <class T1, class T2>
requires(!std::is_same_v<T1, T2>) struct ScalarBinaryOpTraits<
    flexarm::sim::Ranged<T1>, flexarm::sim::Ranged<T2>,
    internal::scalar_sum_op<flexarm::sim::Ranged<T1>, flexarm::sim::Ranged<T2>>> {
  using ReturnType = double;
};
template <class T1, class T2>
requires(!std::is_same_v<T1, T2>) struct ScalarBinaryOpTraits<
    flexarm::sim::Ranged<T1>, flexarm::sim::Ranged<T2>,
    internal::scalar_difference_op<flexarm::sim::Ranged<T1>, flexarm::sim::Ranged<T2>>> {
  using ReturnType = double;
};
// double + Ranged (a product added to a stored quantity): double.
template <class T>
struct ScalarBinaryOpTraits<double, flexarm::sim::Ranged<T>, internal::scalar_sum_op<double, flexarm::sim::Ranged<T>>> {
  using ReturnType = double;
};
template <class T>
struct ScalarBinaryOpTraits<flexarm::sim::Ranged<T>, double, internal::scalar_sum_op<flexarm::sim::Ranged<T>, double>> {
  using ReturnType = double;
};
template <class T>
struct ScalarBinaryOpTraits<double, flexarm::sim::Ranged<T>,
                            internal::scalar_difference_op<double, flexarm::sim::Ranged<T>>> {
  using ReturnType = double;
};
template <class T>
struct ScalarBinaryOpTraits<flexarm::sim::Ranged<T>, double,
                            internal::scalar_difference_op<flexarm::sim::Ranged<T>, double>> {
  using ReturnType = double;
};
template <class T>
struct ScalarBinaryOpTraits<double, flexarm::sim::Ranged<T>,
                            internal::scalar_product_op<double, flexarm::sim::Ranged<T>>> {
  using ReturnType = double;
};
template <class T>
struct ScalarBinaryOpTraits<flexarm::sim::Ranged<T>, double,
                            internal::scalar_product_op<flexarm::sim::Ranged<T>, double>> {
  using ReturnType = double;
};
namespace internal {
template <class T, bool ConjLhs, bool ConjRhs>
struct conj_helper<flexarm::sim::Ranged<T>, flexarm::sim::Ranged<T>, ConjLhs, ConjRhs> {
  using R = flexarm::sim::Ranged<T>;
  using ResultType = double;
  double pmadd(const R& x, const R& y, const double& c) const {
    return static_cast<double>(x) * static_cast<double>(y) + c;
  }
  double pmul(const R& x, const R& y) const { return static_cast<double>(x) * static_cast<double>(y); }
};
}  // namespace internal
}  // namespace Eigen
