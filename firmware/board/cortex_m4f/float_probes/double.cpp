// Must NOT link with flexarm_no_float_link: an int -> double conversion and a double add.
volatile int g_probe_in = 3;
volatile double g_probe_sink = 0.0;

int main() {
  g_probe_sink = static_cast<double>(g_probe_in) + 0.25;
  return 0;
}
