// Cortex-M4F board image for QEMU mps2-an386: runs the shipped float instantiations of
// the firmware core on a few states, checks them against the double instantiation (soft
// float on the M4), prints a bit-exact checksum and instruction counts via semihosting,
// and exits with 0 (ok), 1 (model mismatch) or 2 (control law fault or mismatch).
#include <array>
#include <bit>
#include <cstdint>

#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/model.hpp"
#include "semihosting.hpp"

namespace flexarm::fw {
// Use the explicit instantiations compiled into flexarm_firmware (firmware/src), i.e. the
// code that ships, instead of instantiating the templates again in this translation unit.
extern template ModelTerms<float> compute_model(const ArmParams<float>&, const Vec3<float>&, const Vec3<float>&);
extern template ModelTerms<double> compute_model(const ArmParams<double>&, const Vec3<double>&, const Vec3<double>&);
extern template ControlOutput<float> control_step(const ArmParams<float>&, const ControlParams<float>&,
                                                  ControllerState<float>&, const Measurement<float>&, float);
extern template ControlOutput<double> control_step(const ArmParams<double>&, const ControlParams<double>&,
                                                   ControllerState<double>&, const Measurement<double>&, double);
}  // namespace flexarm::fw

namespace {

using flexarm::board::Line;
namespace fw = flexarm::fw;

// ---- SysTick (ARMv7-M system timer), polled; no interrupt ---------------------------
// On mps2-an386 the processor clock is 25 MHz, so with `-icount shift=0` (1 instruction
// = 1 ns of virtual time) one SysTick count is 40 instructions.
constexpr std::uint32_t kSysTickBase = 0xE000E010U;
constexpr std::uint32_t kInstructionsPerTick = 40U;
volatile std::uint32_t& syst_reg(std::uint32_t offset) {
  return *reinterpret_cast<volatile std::uint32_t*>(kSysTickBase + offset);
}
void systick_start() {
  syst_reg(0x0) = 0U;           // CSR: stop
  syst_reg(0x4) = 0x00FFFFFFU;  // RVR: full 24-bit range
  syst_reg(0x8) = 0U;           // CVR: any write clears
  syst_reg(0x0) = 0x5U;         // CSR: ENABLE | CLKSOURCE (processor clock)
}
std::uint32_t systick_now() { return syst_reg(0x8); }
std::uint32_t systick_elapsed(std::uint32_t from, std::uint32_t to) {
  return (from - to) & 0x00FFFFFFU;  // down-counter
}

// ---- scalars of the results, in a fixed order ---------------------------------------
constexpr int kModelScalars = 34;

template <class S, class Derived>
void put_all(const Eigen::MatrixBase<Derived>& x, std::array<S, kModelScalars>& out, int& k) {
  for (Eigen::Index c = 0; c < x.cols(); ++c)
    for (Eigen::Index r = 0; r < x.rows(); ++r) out[static_cast<std::size_t>(k++)] = x(r, c);
}

template <class S> std::array<S, kModelScalars> flatten(const fw::ModelTerms<S>& m) {
  std::array<S, kModelScalars> a{};
  int k = 0;
  put_all(m.tip_m, a, k);
  put_all(m.je, a, k);
  put_all(m.je_dot_qd, a, k);
  a[static_cast<std::size_t>(k++)] = m.com_x_m;
  put_all(m.h_bm, a, k);
  a[static_cast<std::size_t>(k++)] = m.h_bm_dot_qd;
  put_all(m.hm, a, k);
  put_all(m.cm, a, k);
  a[static_cast<std::size_t>(k++)] = m.hb;
  a[static_cast<std::size_t>(k++)] = m.m_tot;
  a[static_cast<std::size_t>(k++)] = m.det_a;
  put_all(m.kernel, a, k);
  a[static_cast<std::size_t>(k++)] = m.coupling_momentum_Ns;
  return a;
}

// FNV-1a over the IEEE-754 bit patterns: bit-exact, platform-independent definition.
struct Fnv1a {
  std::uint32_t h = 2166136261U;
  void add(float x) {
    const auto bits = std::bit_cast<std::uint32_t>(x);
    for (int i = 0; i < 4; ++i) {
      h ^= (bits >> (8 * i)) & 0xFFU;
      h *= 16777619U;
    }
  }
};

double dabs(double x) { return x < 0.0 ? -x : x; }

/// Largest |f - d| / (|d| + abs_floor) and whether every element is within tolerance.
template <std::size_t N>
bool close(const std::array<float, N>& f, const std::array<double, N>& d, double rel, double abs_floor, double& worst) {
  bool ok = true;
  for (std::size_t i = 0; i < N; ++i) {
    const double fi = static_cast<double>(f[i]);
    const double err = dabs(fi - d[i]);
    const double scaled = err / (dabs(d[i]) + abs_floor);
    if (scaled > worst) worst = scaled;
    if (!(err <= rel * dabs(d[i]) + rel * abs_floor)) ok = false;  // also catches NaN
  }
  return ok;
}

struct State {
  float q[3];
  float qd[3];
};

// A few states: the paper's start [0 20 20] deg at rest, two generic moving states and a
// nearly stretched arm (close to the kinematic singularity, small det A).
constexpr std::array<State, 4> kStates{{
    {{0.0F, 0.349065850F, 0.349065850F}, {0.0F, 0.0F, 0.0F}},
    {{0.3F, -0.8F, 1.2F}, {0.5F, -1.0F, 2.0F}},
    {{-1.0F, 1.5F, -0.4F}, {-2.0F, 0.3F, 1.1F}},
    {{0.1F, 0.05F, -0.02F}, {1.0F, 1.0F, 1.0F}},
}};

template <class S> fw::Vec3<S> vec(const float (&v)[3]) {
  return fw::Vec3<S>(static_cast<S>(v[0]), static_cast<S>(v[1]), static_cast<S>(v[2]));
}

// Inputs and sink of the timing loops: volatile, so the calls cannot be hoisted or dropped.
volatile float g_in[6] = {0.3F, -0.8F, 1.2F, 0.5F, -1.0F, 2.0F};
volatile float g_sink = 0.0F;
float in(int i) { return g_in[i]; }

constexpr std::uint32_t kTimedCalls = 1000U;

/// Instructions per iteration of a loop body, baseline (loads + store only) subtracted.
template <class Body> std::uint32_t time_ticks(Body&& body) {
  systick_start();
  const std::uint32_t t0 = systick_now();
  for (std::uint32_t i = 0; i < kTimedCalls; ++i) body();
  const std::uint32_t t1 = systick_now();
  return systick_elapsed(t0, t1);
}

void print_count(const char* what, std::uint32_t ticks, std::uint32_t base_ticks) {
  const std::uint32_t net = ticks > base_ticks ? ticks - base_ticks : 0U;
  // instructions/call = net * 40 / N, printed with one decimal.
  const std::uint32_t tenths = (net * kInstructionsPerTick * 10U + kTimedCalls / 2U) / kTimedCalls;
  Line()
      .str("flexarm m4f: ")
      .str(what)
      .str(": ")
      .u32(kTimedCalls)
      .str(" calls, ")
      .u32(ticks)
      .str(" ticks (loop baseline ")
      .u32(base_ticks)
      .str("), instructions/call=")
      .u32(tenths / 10U)
      .str(".")
      .u32(tenths % 10U)
      .flush();
}

}  // namespace

int main() {
  int status = 0;
  Fnv1a sum;
  double worst_model = 0.0;

  // ---- compute_model<float> vs <double> ----------------------------------------------
  const fw::ArmParams<float> arm_f{};
  const fw::ArmParams<double> arm_d{};
  for (const State& s : kStates) {
    const auto mf = flatten(fw::compute_model<float>(arm_f, vec<float>(s.q), vec<float>(s.qd)));
    const auto md = flatten(fw::compute_model<double>(arm_d, vec<double>(s.q), vec<double>(s.qd)));
    for (float x : mf) sum.add(x);
    if (!close(mf, md, 1e-4, 1e-3, worst_model)) status = 1;
  }
  const std::uint32_t model_sum = sum.h;
  Line()
      .str("flexarm m4f: compute_model<float> states=")
      .u32(static_cast<std::uint32_t>(kStates.size()))
      .str(" checksum=0x")
      .hex32(model_sum)
      .str(" worst_err_vs_double_ppm=")
      .fixed(static_cast<float>(worst_model * 1e6), 3)
      .flush();

  // ---- control_step<float> vs <double>: three cycles from the paper's start ----------
  {
    const State& s0 = kStates[0];
    fw::Measurement<float> meas_f{};
    meas_f.q_rad = vec<float>(s0.q);
    fw::Measurement<double> meas_d{};
    meas_d.q_rad = vec<double>(s0.q);
    const fw::ScenarioParams<float> sc_f{};
    const fw::ScenarioParams<double> sc_d{};
    const fw::ControlParams<float> cp_f = fw::robust_profile<float>();
    const fw::ControlParams<double> cp_d = fw::robust_profile<double>();
    fw::ControllerState<float> st_f = fw::control_init(arm_f, sc_f, meas_f);
    fw::ControllerState<double> st_d = fw::control_init(arm_d, sc_d, meas_d);
    double worst_ctrl = 0.0;
    bool ok = true;
    std::array<float, 3> tau_f{};
    for (int k = 0; k < 3; ++k) {
      const float t_f = 0.001F * static_cast<float>(k);
      const double t_d = static_cast<double>(t_f);
      const fw::ControlOutput<float> of = fw::control_step(arm_f, cp_f, st_f, meas_f, t_f);
      const fw::ControlOutput<double> od = fw::control_step(arm_d, cp_d, st_d, meas_d, t_d);
      std::array<double, 3> tau_d{};
      for (int i = 0; i < 3; ++i) {
        tau_f[static_cast<std::size_t>(i)] = of.tau_Nm[i];
        tau_d[static_cast<std::size_t>(i)] = od.tau_Nm[i];
        sum.add(of.tau_Nm[i]);
      }
      sum.add(of.det_a);
      sum.add(of.beta);
      ok = ok && of.fault == fw::Fault::kNone && od.fault == fw::Fault::kNone && of.mode == od.mode;
      ok = close(tau_f, tau_d, 1e-3, 1e-3, worst_ctrl) && ok;
    }
    Line()
        .str("flexarm m4f: control_step<float> x3 fault=")
        .str(fw::fault_message(st_f.fault))
        .str(" tau_mNm=")
        .fixed(tau_f[0] * 1e3F, 3)
        .str(",")
        .fixed(tau_f[1] * 1e3F, 3)
        .str(",")
        .fixed(tau_f[2] * 1e3F, 3)
        .str(" worst_err_vs_double_ppm=")
        .fixed(static_cast<float>(worst_ctrl * 1e6), 3)
        .flush();
    if (!ok && status == 0) status = 2;
  }

  // ---- instruction counts (meaningful with qemu -icount shift=0) ----------------------
  {
    // Calibration: a 2-instruction loop (subs; bne) run 100000 times = 200000 instructions.
    std::uint32_t n = 100000U;
    systick_start();
    const std::uint32_t t0 = systick_now();
    asm volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
    const std::uint32_t t1 = systick_now();
    Line()
        .str("flexarm m4f: systick calibration: 200000 instructions = ")
        .u32(systick_elapsed(t0, t1))
        .str(" ticks (expect 5000 with -icount shift=0)")
        .flush();

    const std::uint32_t base = time_ticks([] {
      const fw::Vec3<float> q(in(0), in(1), in(2));
      const fw::Vec3<float> qd(in(3), in(4), in(5));
      g_sink = q[0] + qd[2];
    });
    const std::uint32_t model = time_ticks([&arm_f] {
      const fw::Vec3<float> q(in(0), in(1), in(2));
      const fw::Vec3<float> qd(in(3), in(4), in(5));
      const fw::ModelTerms<float> m = fw::compute_model<float>(arm_f, q, qd);
      g_sink = m.det_a + qd[2];
    });
    print_count("compute_model<float>", model, base);

    fw::Measurement<float> meas{};
    meas.q_rad = vec<float>(kStates[0].q);
    const fw::ControlParams<float> cp = fw::robust_profile<float>();
    const fw::ControllerState<float> st0 = fw::control_init(arm_f, fw::ScenarioParams<float>{}, meas);
    fw::ControllerState<float> st = st0;
    const std::uint32_t base_ctrl = time_ticks([&] {
      st = st0;
      meas.q_rad[0] = in(0) * 0.0F;
      g_sink = meas.q_rad[0] + st.plan_end_s;
    });
    const std::uint32_t ctrl = time_ticks([&] {
      st = st0;
      meas.q_rad[0] = in(0) * 0.0F;
      const fw::ControlOutput<float> o = fw::control_step(arm_f, cp, st, meas, 0.001F);
      g_sink = o.tau_Nm[0];
    });
    print_count("control_step<float>", ctrl, base_ctrl);
  }

  Line()
      .str("flexarm m4f: ")
      .str(status == 0 ? "self-check ok" : "self-check FAILED")
      .str(" checksum=0x")
      .hex32(sum.h)
      .str(" status=")
      .i32(status)
      .flush();
  return status;
}
