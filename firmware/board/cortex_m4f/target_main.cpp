// The firmware cycle on the target: replays a recorded lock-step HIL bus trace
// (docs/target-notes.md). fw::LockstepRunner<S> (the lock-step loop of flexarm-ctl: start-up,
// enable, motion, hold, stop) over a hal::TraceCanPort fed from the trace linked into the
// image (generated header, tools/trace/candump_to_trace.py --header); every frame the
// controller transmits goes out over semihosting as "TX III#DATA". One cycle per SysTick
// interrupt (1 kHz): the main loop sleeps (WFI) until the next tick, runs the cycle and
// measures it with SysTick (with -icount shift=0 one instruction = 1 ns, one SysTick count
// = 40 instructions); "CY <instructions>" per cycle. The stack is painted at start and
// its high-water mark reported at the end.
//
// Built per board with FLEXARM_TARGET_SCALAR (float | fixed) and FLEXARM_TARGET_BOARD.
// Exit: 0 run completed, 3 cycle fault, 1 start-up failed.
#include <array>
#include <cstddef>
#include <cstdint>
#include <new>

#include "flexarm/fw/cycle.hpp"
#include "flexarm/fw/lockstep_runner.hpp"
#include "flexarm/hal/trace_can_port.hpp"
#include "semihosting.hpp"
#include "target_trace.hpp"  // generated: flexarm::trace::kGroups, kFrames

#ifndef FLEXARM_TARGET_BOARD
#define FLEXARM_TARGET_BOARD "mps2-an386"
#endif

namespace fw = flexarm::fw;
namespace hal = flexarm::hal;
using flexarm::board::Line;

#if defined(FLEXARM_TARGET_FIXED)
using Scalar = fw::FixedPoint;
constexpr const char* kScalarName = "fixed";
#else
using Scalar = float;
constexpr const char* kScalarName = "float";
#endif

// The cycle code of flexarm_firmware (firmware/src/instantiations.cpp), as flexarm-ctl.
extern template class flexarm::fw::Cycle<Scalar>;

extern "C" std::uint32_t __stack_limit__[];
extern "C" std::uint32_t __stack_top__[];

namespace {

// ---- SysTick: 1 kHz interrupt on the 25 MHz processor clock ---------------------------
constexpr std::uint32_t kSysTickBase = 0xE000E010U;
constexpr std::uint32_t kTicksPerMs = 25000U;  // mps2: 25 MHz
constexpr std::uint32_t kInstructionsPerCount = 40U;  // -icount shift=0: 1 ns per instruction
volatile std::uint32_t& syst_reg(std::uint32_t offset) {
  return *reinterpret_cast<volatile std::uint32_t*>(kSysTickBase + offset);
}
volatile std::uint32_t g_ms = 0;  // SysTick interrupts taken

void systick_start_1khz() {
  syst_reg(0x0) = 0U;                // CSR: stop
  syst_reg(0x4) = kTicksPerMs - 1U;  // RVR: 1 ms
  syst_reg(0x8) = 0U;                // CVR: clear
  syst_reg(0x0) = 0x7U;              // CSR: ENABLE | TICKINT | CLKSOURCE (processor clock)
}
/// Instructions since the first tick (to one count = 40 instructions). The counter runs
/// RVR..1, 0; it reads 0 when the interrupt is taken (QEMU), then RVR one count later: so
/// 0 is the first position of period ms, RVR the second.
std::uint64_t systick_instr(std::uint32_t ms, std::uint32_t cvr) {
  const std::uint32_t pos = cvr == 0U ? 0U : kTicksPerMs - cvr;
  return (static_cast<std::uint64_t>(ms) * kTicksPerMs + pos) * kInstructionsPerCount;
}
/// A consistent (ms, CVR) pair: re-read if the counter wrapped in between.
void systick_read(std::uint32_t& ms, std::uint32_t& cvr) {
  for (;;) {
    const std::uint32_t a = g_ms;
    const std::uint32_t c = syst_reg(0x8);
    if (g_ms == a) {
      ms = a;
      cvr = c;
      return;
    }
  }
}

// ---- stack painting --------------------------------------------------------------------
constexpr std::uint32_t kPaint = 0xC0FFEE11U;
void paint_stack() {
  std::uint32_t marker = 0;
  const auto* here = &marker;
  // Leave 256 bytes below the current frame untouched.
  for (std::uint32_t* p = __stack_limit__; p + 64 < here; ++p) *p = kPaint;
}
std::uint32_t stack_high_water_bytes() {
  const std::uint32_t* p = __stack_limit__;
  while (p < __stack_top__ && *p == kPaint) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(__stack_top__) -
                                    reinterpret_cast<std::uintptr_t>(p));
}

// ---- output: frames are kept raw during the cycle and written after it --------------
class SemihostingSink final : public hal::TxSink {
 public:
  void transmitted(const hal::CanFrame& f) override {
    if (n_ < pending_.size()) pending_[n_++] = f;
    else ++lost_;
  }
  void flush() {
    for (std::size_t i = 0; i < n_; ++i) {
      const hal::CanFrame& f = pending_[i];
      char* p = line_;
      *p++ = 'T';
      *p++ = 'X';
      *p++ = ' ';
      p = hex(p, f.id & 0x7FFU, 3);
      *p++ = '#';
      for (std::size_t k = 0; k < f.len && k < 8; ++k) p = hex(p, f.data[k], 2);
      *p++ = '\n';
      *p = '\0';
      put(line_);
    }
    n_ = 0;
  }
  void put(const char* s) {
    while (*s != '\0') {
      if (used_ == sizeof buf_ - 1) drain();
      buf_[used_++] = *s++;
    }
  }
  void drain() {
    buf_[used_] = '\0';
    if (used_ > 0) flexarm::board::sh_write0(buf_);
    used_ = 0;
  }
  [[nodiscard]] std::uint32_t lost() const { return lost_; }

 private:
  static char* hex(char* p, std::uint32_t v, int digits) {
    static constexpr char kDigits[] = "0123456789ABCDEF";
    for (int d = digits - 1; d >= 0; --d) *p++ = kDigits[(v >> (4 * d)) & 0xFU];
    return p;
  }
  std::array<hal::CanFrame, 64> pending_{};
  std::size_t n_ = 0;
  std::uint32_t lost_ = 0;
  char line_[32]{};
  char buf_[2048]{};
  std::size_t used_ = 0;
};

char* u32_text(char* p, std::uint32_t v) {
  char tmp[10];
  int k = 0;
  do {
    tmp[k++] = static_cast<char>('0' + v % 10U);
    v /= 10U;
  } while (v != 0U);
  while (k > 0) *p++ = tmp[--k];
  return p;
}

/// The board platform: the replay's virtual wall clock for the lock-step bounds (as on the
/// host), and the SysTick pacing and measurement of every cycle.
class BoardPlatform {
 public:
  BoardPlatform(hal::TraceCanPort& port, SemihostingSink& sink) : replay_(port), sink_(sink) {}
  [[nodiscard]] std::uint64_t wall_ns() const { return replay_.wall_ns(); }
  bool wait_readable(std::uint64_t timeout_ns) { return replay_.wait_readable(timeout_ns); }

  /// Before every cycle: write what the last one sent, then sleep until the next tick.
  void cycle_start(std::uint64_t /*t_ns*/) {
    sink_.flush();
    const std::uint32_t last = g_ms;
    while (g_ms == last) asm volatile("wfi");
    systick_read(ms0_, cvr0_);
  }
  /// After every cycle: its instruction count, overrun if it ran into the next slot.
  void cycle_end() {
    std::uint32_t ms1 = 0;
    std::uint32_t cvr1 = 0;
    systick_read(ms1, cvr1);
    const std::uint64_t n = systick_instr(ms1, cvr1) - systick_instr(ms0_, cvr0_);
    if (ms1 != ms0_) ++overruns_;
    if (n > max_) max_ = n;
    sink_.flush();
    char line[80] = {'C', 'Y', ' '};
    char* p = u32_text(line + 3, static_cast<std::uint32_t>(n));
    *p++ = '\n';
    *p = '\0';
    sink_.put(line);
  }
  [[nodiscard]] std::uint32_t overruns() const { return overruns_; }
  [[nodiscard]] std::uint64_t max_instructions() const { return max_; }

 private:
  fw::TraceReplayPlatform<hal::TraceCanPort> replay_;
  SemihostingSink& sink_;
  std::uint32_t ms0_ = 0;
  std::uint32_t cvr0_ = 0;
  std::uint32_t overruns_ = 0;
  std::uint64_t max_ = 0;
};

/// Static storage for one T, constructed in main and never destroyed: a static object
/// with a destructor would register it with __cxa_atexit (no __dso_handle without crt0).
template <class T>
struct Static {
  alignas(T) std::array<std::byte, sizeof(T)> raw;
  template <class... A>
  T& make(A&&... a) {
    return *::new (static_cast<void*>(raw.data())) T(static_cast<A&&>(a)...);
  }
};

fw::CycleConfig<Scalar> make_config() {
  fw::CycleConfig<Scalar> cc{};
  cc.lockstep = true;
  return cc;
}
// Static: the cycle object is large (Eigen fixed-size members); not on the 16 KiB stack.
// Constructed in main (placement new; nothing is ever allocated or deleted).
Static<SemihostingSink> g_sink;
Static<hal::TraceCanPort> g_port;
Static<fw::CycleConfig<Scalar>> g_cc;
Static<fw::LockstepRunner<Scalar>> g_runner;
Static<BoardPlatform> g_platform;

}  // namespace

// The deleting destructors of the classes with virtual destructors (CanPort, Clock,
// TxSink) reference operator delete; nothing is ever deleted here. operator new stays
// undefined (__wrap_malloc), so an allocation is still a link error.
void operator delete(void*) noexcept { flexarm::board::sh_exit(104); }
void operator delete(void*, std::size_t) noexcept { flexarm::board::sh_exit(104); }

extern "C" void SysTick_Handler() { g_ms = g_ms + 1U; }

int main() {
  paint_stack();
  auto& sink = g_sink.make();
  auto& port = g_port.make(std::span<const hal::TraceGroup>(flexarm::trace::kGroups),
                           std::span<const hal::TraceFrame>(flexarm::trace::kFrames), sink);
  const auto& cc = g_cc.make(make_config());
#if defined(FLEXARM_TARGET_FIXED)
  // The estimator designed at compile time: no floating point at run time (Cortex-M3).
  static constexpr fw::BaseEstimator<Scalar> kEstimator = [] {
    fw::BaseEstimator<Scalar> e{};
    e.init(fw::design_estimator_scalar(fw::ArmParams<Scalar>{}, fw::EstimatorParams<Scalar>{}));
    return e;
  }();
  static constexpr bool kEstimatorOk =
      fw::design_estimator_scalar(fw::ArmParams<Scalar>{}, fw::EstimatorParams<Scalar>{}).ok;
  auto& runner = g_runner.make(port, cc, fw::LockstepRunConfig{}, kEstimator, kEstimatorOk);
#else
  auto& runner = g_runner.make(port, cc, fw::LockstepRunConfig{});
#endif
  auto& platform = g_platform.make(port, sink);
  Line().str("flexarm target: board=").str(FLEXARM_TARGET_BOARD).str(" scalar=").str(kScalarName).flush();
  systick_start_1khz();
  const fw::LockstepRunResult r =
      runner.run(platform, [&platform](const fw::CycleReport<Scalar>&) { platform.cycle_end(); });
  sink.flush();
  sink.drain();
  const std::uint32_t stack = stack_high_water_bytes();
  Line()
      .str("flexarm target: started=")
      .u32(r.started ? 1U : 0U)
      .str(" cycles=")
      .u32(static_cast<std::uint32_t>(r.cycles))
      .str(" run_cycles=")
      .u32(static_cast<std::uint32_t>(r.run_cycles))
      .str(" incomplete=")
      .u32(static_cast<std::uint32_t>(r.incomplete_cycles))
      .str(" fault=")
      .str(fw::fault_cause_message(r.fault.cause))
      .flush();
  Line()
      .str("flexarm target: overruns=")
      .u32(platform.overruns())
      .str(" max_instructions=")
      .u32(static_cast<std::uint32_t>(platform.max_instructions()))
      .str(" stack_high_water_bytes=")
      .u32(stack)
      .str(" tx_lost=")
      .u32(sink.lost())
      .str(" groups_delivered=")
      .u32(static_cast<std::uint32_t>(port.groups_delivered()))
      .flush();
  if (!r.started) return 1;
  return r.faulted ? 3 : 0;
}
