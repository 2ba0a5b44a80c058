// Heap probe (control): no allocation. Must link with the image's flags and linker
// script, so a failure of the other probes is due to the heap and nothing else.
#include <Eigen/Core>

volatile float g_probe_sink = 0.0F;

int main() {
  const float v = g_probe_sink;
  const Eigen::Matrix3f m = Eigen::Matrix3f::Identity() * v;
  g_probe_sink = m.sum();
  return 0;
}
