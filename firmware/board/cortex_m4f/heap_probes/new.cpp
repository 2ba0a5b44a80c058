// Heap probe: operator new[] (libstdc++ -> malloc). Must FAIL to link (undefined __wrap_malloc).
volatile int g_probe_sink = 0;

int main() {
  int* p = new int[4];
  p[0] = g_probe_sink;
  g_probe_sink = p[0];
  delete[] p;
  return 0;
}
