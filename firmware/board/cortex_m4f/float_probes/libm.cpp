// Must NOT link with flexarm_no_float_link: a libm function (libm is not linked).
#include <cmath>

volatile float g_probe_sink = 0.5F;

int main() {
  const float x = g_probe_sink;
  g_probe_sink = sinf(x);
  return 0;
}
