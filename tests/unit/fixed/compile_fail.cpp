// Compiled by CTest with one FLEXARM_CASE_* defined: each must fail to compile
// (WILL_FAIL); with none defined (fixed.compile_fails.control) it must compile, so a
// failure above is the case itself and not a broken include path.
#include <cstdint>

#include "flexarm/fw/fixed.hpp"

using A = flexarm::fx::Fixed<std::int32_t, -20>;
using B = flexarm::fx::Fixed<std::int32_t, -10>;

int main() {
  const A a(1.5);
  const B b(2.0);
#if defined(FLEXARM_CASE_int64_product)
  const auto p = (a * b) * a;  // int64 intermediate times int32: no 128-bit arithmetic
  (void)p;
#elif defined(FLEXARM_CASE_format_mismatch)
  const A c = b;  // Q-10 into Q-20 without an explicit conversion
  (void)c;
#else
  const A c = A(a * b);  // the right way: convert at a named quantity
  (void)c;
#endif
  return 0;
}
