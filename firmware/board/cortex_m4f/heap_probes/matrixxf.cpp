// Heap probe: a dynamic-size Eigen matrix (Eigen::aligned_malloc -> malloc). Must FAIL to
// link (undefined __wrap_malloc / __wrap_free). EIGEN_NO_MALLOC is defined (flexarm_embedded)
// but under NDEBUG it is only a removed runtime assert: the link is the real guarantee.
#include <Eigen/Core>

volatile float g_probe_sink = 0.0F;
volatile int g_probe_n = 4;

int main() {
  const int n = g_probe_n;
  const float v = g_probe_sink;
  const Eigen::MatrixXf m = Eigen::MatrixXf::Constant(n, n, v);
  g_probe_sink = m.sum();
  return 0;
}
