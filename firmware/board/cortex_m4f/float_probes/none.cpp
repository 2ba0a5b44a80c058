// Control for the no-floating-point negative test: integer and fx::Fixed arithmetic only,
// so it must link with flexarm_no_float_link (a failure of the others is due to floating
// point, not to the set-up).
#include "flexarm/fw/fixed.hpp"

volatile std::int32_t g_probe_sink = 0;

int main() {
  using F = flexarm::fx::Fixed<std::int32_t, -20>;
  const F a = F::from_raw(g_probe_sink);
  const F b = F::from_raw(3 << 20);
  g_probe_sink = static_cast<std::int32_t>(F(a * b).raw());
  return 0;
}
