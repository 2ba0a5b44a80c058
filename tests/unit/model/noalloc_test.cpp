// The control step allocates nothing. This binary replaces global operator new/delete
// and malloc/calloc/realloc with counting versions, runs thousands of control steps
// through the singularity neighbourhood (all three strategies, double and float), and
// fails if any allocation happened inside the measured region.
#include <cstdio>
#include <cstdlib>
#include <new>

#include "flexarm/fw/control_law.hpp"
#include "model_rk4.hpp"

namespace {
bool g_counting = false;
long g_allocs = 0;
// glibc's own allocator entry points (the counting versions below forward to them); the
// names are glibc's, hence reserved.
// NOLINTBEGIN(bugprone-reserved-identifier)
extern "C" void* __libc_malloc(std::size_t n);
extern "C" void* __libc_calloc(std::size_t count, std::size_t n);
extern "C" void* __libc_realloc(void* p, std::size_t n);
extern "C" void __libc_free(void* p);
// NOLINTEND(bugprone-reserved-identifier)
}  // namespace

// The parameters carry glibc's names (<stdlib.h>): readability-inconsistent-declaration-
// parameter-name compares them with that declaration and reports in /usr/include/stdlib.h,
// where no NOLINT can go; the names are reserved identifiers, hence the NOLINT here.
// NOLINTBEGIN(bugprone-reserved-identifier)
extern "C" void* malloc(std::size_t __size) {
  if (g_counting) ++g_allocs;
  return __libc_malloc(__size);
}
extern "C" void* calloc(std::size_t __nmemb, std::size_t __size) {
  if (g_counting) ++g_allocs;
  return __libc_calloc(__nmemb, __size);
}
extern "C" void* realloc(void* __ptr, std::size_t __size) {
  if (g_counting) ++g_allocs;
  return __libc_realloc(__ptr, __size);
}
extern "C" void free(void* __ptr) { __libc_free(__ptr); }
// NOLINTEND(bugprone-reserved-identifier)
void* operator new(std::size_t n) {
  if (g_counting) ++g_allocs;
  void* p = __libc_malloc(n == 0 ? 1 : n);
  if (p == nullptr) std::abort();
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t /*size*/) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t /*size*/) noexcept { __libc_free(p); }

namespace fw = flexarm::fw;

template <class S> long steps(fw::Strategy strategy, long& n_steps, long& n_inside) {
  const fw::ArmParams<S> arm{};
  const fw::ControlParams<S> cp = fw::robust_profile<S>();
  fw::ScenarioParams<S> sc{};
  sc.strategy = strategy;
  const fw::ArmParams<double> armd{};
  flexarm::test::FullState s;
  s.q = sc.q0_rad.template cast<double>();
  fw::Measurement<S> m{};
  m.q_rad = sc.q0_rad;
  auto st = fw::control_init(arm, sc, m);
  for (int k = 0; k < 4000; ++k) {
    m.q_rad = s.q.cast<S>();
    m.qd_rad_s = s.qd.cast<S>();
    m.base_deflection_m = S(s.xb);
    m.base_velocity_m_s = S(s.vb);
    g_counting = true;
    const auto out = fw::control_step(arm, cp, st, m, S(k) * S(1e-3));
    g_counting = false;
    ++n_steps;
    if (out.mode == fw::Mode::kNeighbourhood) ++n_inside;
    for (int j = 0; j < 10; ++j) s = flexarm::test::rk4_step(armd, s, out.tau_Nm.template cast<double>(), 1e-4);
  }
  return g_allocs;
}

int main() {
  long n_steps = 0;
  long n_inside = 0;
  for (auto strat : {fw::Strategy::kVibrationSuppressionOn, fw::Strategy::kVibrationSuppressionOff,
                     fw::Strategy::kMomentumConservation}) {
    steps<double>(strat, n_steps, n_inside);
    steps<float>(strat, n_steps, n_inside);
  }
  std::printf("control steps: %ld (inside neighbourhood: %ld), allocations: %ld\n", n_steps, n_inside, g_allocs);
  // The run must actually have exercised the neighbourhood branches.
  if (n_inside == 0) {
    std::printf("FAIL: no step inside the neighbourhood\n");
    return 1;
  }
  return g_allocs == 0 ? 0 : 1;
}
