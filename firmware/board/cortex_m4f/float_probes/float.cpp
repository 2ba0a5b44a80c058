// Must NOT link with flexarm_no_float_link: a float multiply is __aeabi_fmul on a core
// without FPU. (volatile: the value is not known at compile time.)
volatile float g_probe_sink = 1.5F;

int main() {
  g_probe_sink = g_probe_sink * 3.0F;
  return 0;
}
