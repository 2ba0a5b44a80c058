// flexarm-step-count: runs N control steps in one region, for instruction counting under
//   valgrind --tool=callgrind --toggle-collect='*control_step<double>(*, double)'
//            flexarm-step-count double inside 1000
// (tools/bench.sh). control_step is called through the explicit instantiations compiled
// into flexarm_firmware (extern template below), so callgrind sees it as one function
// and counts exactly the instructions of the steps: Ir / N is a repeatable per-step figure.
// The pattern matches the outer overload (time last) alone; see tools/bench.sh.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "bench_states.hpp"
#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/scalar.hpp"

namespace flexarm::fw {
extern template ControlOutput<double> control_step(const ArmParams<double>&, const ControlParams<double>&,
                                                   ControllerState<double>&, const Measurement<double>&, double);
extern template ControlOutput<float> control_step(const ArmParams<float>&, const ControlParams<float>&,
                                                  ControllerState<float>&, const Measurement<float>&, float);
extern template ControlOutput<FixedPoint> control_step(const ArmParams<FixedPoint>&, const ControlParams<FixedPoint>&,
                                                       ControllerState<FixedPoint>&, const Measurement<FixedPoint>&,
                                                       Time_s<FixedPoint>);
}  // namespace flexarm::fw

namespace {

template <class S> int run(flexarm::bench::Region region, long n) {
  flexarm::fw::Mode mode{};
  auto in = flexarm::bench::make_step_inputs<S>(region, mode);
  if (mode != flexarm::bench::wanted_mode(region)) {
    std::fprintf(stderr, "set-up did not reach the wanted mode (got %d)\n", static_cast<int>(mode));
    return 1;
  }
  flexarm::fw::ControlOutput<S> out{};
  out.mode = mode;
  for (long i = 0; i < n; ++i) out = flexarm::fw::control_step(in.arm, in.cp, in.st, in.meas, in.t_s);
  if (out.mode != flexarm::bench::wanted_mode(region)) {
    std::fprintf(stderr, "mode changed during the run\n");
    return 1;
  }
  std::printf("%ld steps, mode %d, tau [%.6g %.6g %.6g] Nm\n", n, static_cast<int>(out.mode),
              flexarm::fw::to_double(out.tau_Nm[0]), flexarm::fw::to_double(out.tau_Nm[1]),
              flexarm::fw::to_double(out.tau_Nm[2]));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const bool scalar_ok =
      std::strcmp(argv[1], "double") == 0 || std::strcmp(argv[1], "float") == 0 || std::strcmp(argv[1], "fixed") == 0;
  if (argc != 4 || !scalar_ok || (std::strcmp(argv[2], "inside") != 0 && std::strcmp(argv[2], "outside") != 0)) {
    std::fprintf(stderr, "usage: flexarm-step-count double|float|fixed inside|outside N\n");
    return 2;
  }
  const auto region =
      std::strcmp(argv[2], "inside") == 0 ? flexarm::bench::Region::kInside : flexarm::bench::Region::kOutside;
  const long n = std::strtol(argv[3], nullptr, 10);
  if (std::strcmp(argv[1], "fixed") == 0) return run<flexarm::fw::FixedPoint>(region, n);
  return std::strcmp(argv[1], "double") == 0 ? run<double>(region, n) : run<float>(region, n);
}
