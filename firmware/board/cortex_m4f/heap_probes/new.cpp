// Heap probe: operator new[] (libstdc++ -> malloc). Must FAIL to link (undefined __wrap_malloc).
// The pointer escapes into a volatile global: otherwise GCC elides the new/delete pair
// (allowed since C++14) and the probe would link without testing anything.
int* volatile g_probe_ptr = nullptr;

int main() {
  g_probe_ptr = new int[4];
  return 0;
}
