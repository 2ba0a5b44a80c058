// The firmware cycle on the target: replays a recorded lock-step HIL bus trace
// (docs/cross.md "Trace replay images"). fw::LockstepRunner<S> (the lock-step loop of
// flexarm-ctl: start-up, enable, motion, hold, stop) over a hal::BasicTraceCanPort fed from the
// trace linked into the image (generated header, tools/trace/candump_to_trace.py --header).
//
// Timing: the 1 kHz SysTick interrupt pends PendSV (lowest priority), which runs one cycle
// (LockstepRunner::step). A tick that arrives while a cycle still runs is an overrun,
// counted by the SysTick handler itself. The replay runs twice (pass 1 and 2, the second
// on fresh objects: >= 10 s of SysTick time with the cycle attached); pass 2 must send the
// same frames (FNV-1a over all of them).
//
// Output (semihosting), written after each cycle's measured part: pass 1's frames as
// "TX III#DATA", per cycle "CY <total> <receive> <monitor> <estimate> <law> <transmit>
// <other>" instructions (-icount shift=0: one instruction = 1 ns, one SysTick count = 40
// instructions), measured by a fw::Cycle observer at the cycle's section boundaries, the
// observer's own cost subtracted. The stack is painted at start and its high-water mark
// reported at the end.
//
// Built per board with FLEXARM_TARGET_SCALAR (float | fixed) and FLEXARM_TARGET_BOARD.
// Exit: 0 run completed, 3 cycle fault, 1 start-up failed, 4 pass 2 differs from pass 1.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <atomic>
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
using flexarm::board::u32_text;

#if defined(FLEXARM_TARGET_FIXED)
using Scalar = fw::FixedPoint;
constexpr const char* kScalarName = "fixed";
#else
using Scalar = float;
constexpr const char* kScalarName = "float";
#endif

extern "C" std::uint32_t __stack_limit__[];
extern "C" std::uint32_t __stack_top__[];

namespace {

// ---- SysTick: 1 kHz interrupt on the 25 MHz processor clock; PendSV runs the cycle -----
constexpr std::uint32_t kSysTickBase = 0xE000E010U;
constexpr std::uint32_t kIcsr = 0xE000ED04U;   // ICSR: PENDSVSET bit 28
constexpr std::uint32_t kShpr3 = 0xE000ED20U;  // SHPR3: PendSV priority bits 16-23
constexpr std::uint32_t kPendSvSet = 1U << 28U;
constexpr std::uint32_t kTicksPerMs = 25000U;         // mps2: 25 MHz
constexpr std::uint32_t kInstructionsPerCount = 40U;  // -icount shift=0: 1 ns per instruction
volatile std::uint32_t& reg(std::uint32_t address) { return *reinterpret_cast<volatile std::uint32_t*>(address); }
volatile std::uint32_t& syst_reg(std::uint32_t offset) { return reg(kSysTickBase + offset); }
volatile std::uint32_t g_ms = 0;             // SysTick interrupts taken
volatile bool g_cycling = false;             // a tick pends PendSV (one cycle)
volatile bool g_in_cycle = false;            // PendSV is running a cycle
volatile bool g_run_over = false;            // the last step() returned false
volatile std::uint32_t g_overruns = 0;       // ticks taken while a cycle ran
volatile std::uint32_t g_ticks_cycling = 0;  // ticks taken while cycling

void systick_start_1khz() {
  reg(kShpr3) = reg(kShpr3) | (0xFFU << 16U);  // PendSV: lowest priority; SysTick stays 0
  syst_reg(0x0) = 0U;                          // CSR: stop
  syst_reg(0x4) = kTicksPerMs - 1U;            // RVR: 1 ms
  syst_reg(0x8) = 0U;                          // CVR: clear
  syst_reg(0x0) = 0x7U;                        // CSR: ENABLE | TICKINT | CLKSOURCE (processor clock)
}
/// Instructions since the first tick (to one count = 40 instructions). The counter runs
/// RVR..1, 0; it reads 0 when the interrupt is taken (QEMU), then RVR one count later: so
/// 0 is the first position of period ms, RVR the second.
std::uint64_t systick_instr(std::uint32_t ms, std::uint32_t cvr) {
  const std::uint32_t pos = cvr == 0U ? 0U : kTicksPerMs - cvr;
  return (static_cast<std::uint64_t>(ms) * kTicksPerMs + pos) * kInstructionsPerCount;
}
/// A consistent (ms, CVR) pair: re-read if the counter wrapped in between.
inline void systick_read(std::uint32_t& ms, std::uint32_t& cvr) {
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

// ---- the cycle observer: a SysTick stamp at every section boundary -------------------
struct Mark {
  std::uint32_t ms = 0;
  std::uint32_t cvr = 0;
  fw::CycleSection section = fw::CycleSection::kEnd;
};
struct Marks {
  std::array<Mark, 48> m{};
  std::size_t n = 0;
};
Marks g_marks;
/// From now on the cycle is in `s` (kEnd: outside the cycle's sections, "other").
inline void mark(fw::CycleSection s) {
  const std::size_t i = g_marks.n;
  if (i < g_marks.m.size()) {
    Mark& k = g_marks.m[i];
    systick_read(k.ms, k.cvr);
    k.section = s;
    g_marks.n = i + 1;
  }
}
/// fw::Cycle's observer on this board (the default one, fw::NoCycleObserver, is empty).
struct BoardObserver {
  void section(fw::CycleSection s) const { mark(s); }
};
/// Instructions one mark() costs (measured at start, with 32 marks in a row): subtracted
/// from every section span (a span contains the end of one mark and the start of the next).
std::uint32_t g_mark_cost = 0;
void calibrate_marks() {
  g_marks.n = 0;
  for (int k = 0; k < 33; ++k) mark(fw::CycleSection::kEnd);
  g_mark_cost = static_cast<std::uint32_t>(
      (systick_instr(g_marks.m[32].ms, g_marks.m[32].cvr) - systick_instr(g_marks.m[0].ms, g_marks.m[0].cvr)) / 32U);
  g_marks.n = 0;
}

/// One cycle's instructions per section (index: CycleSection; kEnd = "other") and total.
struct CycleCost {
  std::array<std::uint32_t, fw::kCycleSections + 1> section{};
  std::uint32_t total = 0;
};
CycleCost cycle_cost(const Marks& mk) {
  CycleCost c{};
  for (std::size_t i = 0; i + 1 < mk.n; ++i) {
    const std::uint64_t span = systick_instr(mk.m[i + 1].ms, mk.m[i + 1].cvr) - systick_instr(mk.m[i].ms, mk.m[i].cvr);
    const std::uint32_t v = span > g_mark_cost ? static_cast<std::uint32_t>(span) - g_mark_cost : 0U;
    c.section[static_cast<std::size_t>(mk.m[i].section)] += v;
    c.total += v;
  }
  return c;
}

// ---- stack painting --------------------------------------------------------------------
constexpr std::uint32_t kPaint = 0xC0FFEE11U;
// In integer addresses: __stack_limit__, __stack_top__ and a local are distinct objects to
// the compiler, and comparing pointers into them is undefined (with the joint observer's
// inlining GCC folded the scan's bound test, and the M3 image reported 16384 B for 2688 B).
void paint_stack() {
  std::uint32_t marker = 0;
  const auto here = reinterpret_cast<std::uintptr_t>(&marker);
  // Leave 256 bytes below the current frame untouched.
  for (auto a = reinterpret_cast<std::uintptr_t>(__stack_limit__); a + 256 < here; a += 4) {
    *reinterpret_cast<volatile std::uint32_t*>(a) = kPaint;
  }
}
std::uint32_t stack_high_water_bytes() {
  const auto top = reinterpret_cast<std::uintptr_t>(__stack_top__);
  auto a = reinterpret_cast<std::uintptr_t>(__stack_limit__);
  while (a < top && *reinterpret_cast<const volatile std::uint32_t*>(a) == kPaint) a += 4;
  return static_cast<std::uint32_t>(top - a);
}

// ---- output: frames are kept raw during the cycle and written after it --------------
class SemihostingSink final : public hal::TxSink {
 public:
  void transmitted(const hal::CanFrame& f) override { transmitted_all({&f, 1}); }
  /// The batch in one call (TraceCanPort::send), each frame kept raw until flush(): room
  /// checked once per batch (frames past it are counted lost), then one copy per frame.
  void transmitted_all(std::span<const hal::CanFrame> frames) override {
    std::size_t take = frames.size();
    if (take > pending_.size() - n_) {  // full (not in the replay: flush() empties it every cycle)
      take = pending_.size() - n_;
      lost_ += static_cast<std::uint32_t>(frames.size() - take);
    }
    Sent* const out = pending_.data() + n_;
    for (std::size_t k = 0; k < take; ++k) keep(out[k], frames[k]);
    n_ += take;
  }
  /// Hashes the pending frames (FNV-1a over id, len, data) and, if print, writes them.
  void flush(bool print) {
    for (std::size_t i = 0; i < n_; ++i) {
      const Sent& f = pending_[i];
      const std::uint32_t id = f.id();
      const std::uint8_t len = f.len();
      hash(id & 0xFFU);
      hash((id >> 8U) & 0xFFU);
      hash(len);
      for (std::size_t k = 0; k < len && k < 8; ++k) hash(f.data(k));
      if (!print) continue;
      char* p = line_;
      *p++ = 'T';
      *p++ = 'X';
      *p++ = ' ';
      p = flexarm::board::hex_text(p, id & 0x7FFU, 3, true);
      *p++ = '#';
      for (std::size_t k = 0; k < len && k < 8; ++k) p = flexarm::board::hex_text(p, f.data(k), 2, true);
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
  [[nodiscard]] std::uint32_t fnv() const { return fnv_; }
  void reset_hash() { fnv_ = kFnvBasis; }

 private:
  static constexpr std::uint32_t kFnvBasis = 2166136261U;
  static constexpr std::uint32_t kFnvPrime = 16777619U;
  void hash(std::uint32_t byte) { fnv_ = (fnv_ ^ byte) * kFnvPrime; }
  /// Classical frames only (the trace has no CAN FD): id, len and the 8 data bytes, as a
  /// CAN controller's transmit mailbox would take them, kept as the CanFrame's first 16
  /// bytes (id, len, fd, rtr, data bytes 0..8): one aligned 16-byte copy per frame (four
  /// loads and stores), read back field by field in flush().
  struct Sent {
    alignas(hal::CanFrame) std::array<std::uint8_t, 16> raw{};
    [[nodiscard]] std::uint32_t id() const {
      std::uint32_t v = 0;
      std::memcpy(&v, raw.data() + offsetof(hal::CanFrame, id), sizeof v);
      return v;
    }
    [[nodiscard]] std::uint8_t len() const { return raw[offsetof(hal::CanFrame, len)]; }
    [[nodiscard]] std::uint8_t data(std::size_t k) const { return raw[offsetof(hal::CanFrame, data) + k]; }
  };
  static_assert(offsetof(hal::CanFrame, data) + hal::CanFrame::kMaxClassicalLen <= sizeof(Sent::raw) &&
                sizeof(Sent::raw) <= sizeof(hal::CanFrame));
  static void keep(Sent& s, const hal::CanFrame& f) { std::memcpy(s.raw.data(), &f, sizeof s.raw); }
  std::array<Sent, 64> pending_{};
  std::size_t n_ = 0;
  std::uint32_t lost_ = 0;
  std::uint32_t fnv_ = kFnvBasis;
  char line_[32]{};
  char buf_[2048]{};
  std::size_t used_ = 0;
};

/// The board's port: the trace, its frames sent to the sink by a direct call.
using BoardPort = hal::BasicTraceCanPort<SemihostingSink>;

/// The board platform: the replay's virtual wall clock for the lock-step bounds (as on the
/// host), and the measurement of every cycle.
class BoardPlatform {
 public:
  BoardPlatform(BoardPort& port, SemihostingSink& sink, bool print) : replay_(port), sink_(sink), print_(print) {}
  [[nodiscard]] std::uint64_t wall_ns() const { return replay_.wall_ns(); }
  bool wait_readable(std::uint64_t timeout_ns) { return replay_.wait_readable(timeout_ns); }
  void sleep_until(std::uint64_t abs_ns) { replay_.sleep_until(abs_ns); }  // lock-step only: not called

  /// Before every cycle (in PendSV): the measurement starts.
  void cycle_start(std::uint64_t /*t_ns*/) {
    g_marks.n = 0;
    mark(fw::CycleSection::kEnd);
  }
  /// After every cycle's work (on_cycle): the measurement ends.
  void cycle_end() {
    mark(fw::CycleSection::kEnd);
    last_ = cycle_cost(g_marks);
    if (last_.total > max_) max_ = last_.total;
    if (g_marks.n == g_marks.m.size()) ++marks_full_;
  }
  /// After the cycle (PendSV, outside the measured part): its frames and "CY ..." out.
  void write_cycle() {
    sink_.flush(print_);
    if (!print_) return;
    char line[96] = {'C', 'Y', ' '};
    char* p = u32_text(line + 3, last_.total);
    for (const std::uint32_t v : last_.section) {
      *p++ = ' ';
      p = u32_text(p, v);
    }
    *p++ = '\n';
    *p = '\0';
    sink_.put(line);
  }
  [[nodiscard]] std::uint32_t max_instructions() const { return max_; }
  [[nodiscard]] std::uint32_t marks_full() const { return marks_full_; }

 private:
  fw::TraceReplayPlatform<BoardPort> replay_;
  SemihostingSink& sink_;
  bool print_ = true;
  CycleCost last_{};
  std::uint32_t max_ = 0;
  std::uint32_t marks_full_ = 0;
};

/// Static storage for one T, constructed in main and never destroyed: a static object
/// with a destructor would register it with __cxa_atexit (no __dso_handle without crt0).
template <class T> struct Static {
  alignas(T) std::array<std::byte, sizeof(T)> raw;
  template <class... A> T& make(A&&... a) { return *::new (static_cast<void*>(raw.data())) T(static_cast<A&&>(a)...); }
};

// The board's port type is known (final): the runner's LoopPort calls it directly.
using Runner = fw::LockstepRunner<Scalar, BoardObserver, BoardPort>;

fw::CycleConfig<Scalar> make_config() {
  fw::CycleConfig<Scalar> cc{};
  cc.lockstep = true;
  return cc;
}
// Static: the cycle object is large (Eigen fixed-size members); not on the 16 KiB stack.
// Constructed in main (placement new; nothing is ever allocated or deleted), again for
// pass 2 (no destructor to run: nothing is owned).
Static<SemihostingSink> g_sink;
Static<BoardPort> g_port;
Static<fw::CycleConfig<Scalar>> g_cc;
Static<Runner> g_runner;
Static<BoardPlatform> g_platform;
// What PendSV works on (set before g_cycling).
Runner* g_run = nullptr;
BoardPlatform* g_plat = nullptr;

Runner& make_runner(BoardPort& port, const fw::CycleConfig<Scalar>& cc) {
#if defined(FLEXARM_TARGET_FIXED)
  // The observers designed at compile time: no floating point at run time (Cortex-M3).
  static constexpr fw::Estimators<Scalar> kEstimators =
      fw::make_estimators(fw::ArmParams<Scalar>{}, fw::EstimatorParams<Scalar>{});
  return g_runner.make(port, cc, fw::LockstepRunConfig{}, kEstimators);
#else
  return g_runner.make(port, cc, fw::LockstepRunConfig{});
#endif
}

struct PassResult {
  fw::LockstepRunResult r{};
  std::uint32_t fnv = 0;
  std::uint32_t max_instructions = 0;
  std::uint32_t marks_full = 0;
  std::size_t groups_delivered = 0;
};

/// One replay of the whole trace: start-up in main, then one cycle per SysTick (PendSV)
/// until the run is over.
PassResult run_pass(SemihostingSink& sink, const fw::CycleConfig<Scalar>& cc, bool print) {
  auto& port = g_port.make(std::span<const hal::TraceGroup>(flexarm::trace::kGroups),
                           std::span<const hal::TraceFrame>(flexarm::trace::kFrames), sink);
  Runner& runner = make_runner(port, cc);
  BoardPlatform& platform = g_platform.make(port, sink, print);
  sink.reset_hash();
  PassResult res{};
  const bool started = runner.start(platform);
  sink.flush(print);
  if (started) {
    g_run = &runner;
    g_plat = &platform;
    g_run_over = false;
    std::atomic_signal_fence(std::memory_order_seq_cst);
    g_cycling = true;
    while (!g_run_over) asm volatile("wfi");
    res.r = runner.stop();
  } else {
    res.r = runner.stop();
    res.r.started = false;
  }
  sink.flush(print);
  sink.drain();
  res.fnv = sink.fnv();
  res.max_instructions = platform.max_instructions();
  res.marks_full = platform.marks_full();
  res.groups_delivered = port.groups_delivered();
  return res;
}

}  // namespace

// The deleting destructors of the classes with virtual destructors (CanPort, Clock,
// TxSink) reference operator delete; nothing is ever deleted here. operator new stays
// undefined (__wrap_malloc), so an allocation is still a link error.
void operator delete(void*) noexcept { flexarm::board::sh_exit(104); }
void operator delete(void*, std::size_t) noexcept { flexarm::board::sh_exit(104); }

extern "C" void SysTick_Handler() {
  g_ms = g_ms + 1U;
  if (g_in_cycle) {
    g_overruns = g_overruns + 1U;  // the cycle of an earlier tick still runs
    return;
  }
  if (g_cycling) {
    g_ticks_cycling = g_ticks_cycling + 1U;
    reg(kIcsr) = kPendSvSet;
  }
}

extern "C" void PendSV_Handler() {
  if (!g_cycling) return;
  g_in_cycle = true;
  const bool more = g_run->step(*g_plat, [](const fw::CycleReport<Scalar>&) { g_plat->cycle_end(); });
  g_in_cycle = false;
  g_plat->write_cycle();
  if (!more) {
    g_cycling = false;
    g_run_over = true;
  }
}

int main() {
  paint_stack();
  auto& sink = g_sink.make();
  const auto& cc = g_cc.make(make_config());
  Line().str("flexarm target: board=").str(FLEXARM_TARGET_BOARD).str(" scalar=").str(kScalarName).flush();
  systick_start_1khz();
  calibrate_marks();
  const PassResult p1 = run_pass(sink, cc, true);
  const std::uint32_t ms1 = g_ms;
  const std::uint32_t overruns1 = g_overruns;
  const PassResult p2 = p1.r.started ? run_pass(sink, cc, false) : PassResult{};
  const std::uint32_t stack = stack_high_water_bytes();
  const auto& r = p1.r;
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
      .u32(overruns1)
      .str(" max_instructions=")
      .u32(p1.max_instructions)
      .str(" mark_cost_instructions=")
      .u32(g_mark_cost)
      .str(" marks_full=")
      .u32(p1.marks_full + p2.marks_full)
      .str(" stack_high_water_bytes=")
      .u32(stack)
      .str(" tx_lost=")
      .u32(sink.lost())
      .str(" groups_delivered=")
      .u32(static_cast<std::uint32_t>(p1.groups_delivered))
      .flush();
  const bool same = p2.r.started && p2.fnv == p1.fnv && p2.r.cycles == p1.r.cycles && !p2.r.faulted;
  Line()
      .str("flexarm target: pass2_identical=")
      .u32(same ? 1U : 0U)
      .str(" pass2_cycles=")
      .u32(static_cast<std::uint32_t>(p2.r.cycles))
      .str(" pass2_max_instructions=")
      .u32(p2.max_instructions)
      .str(" tx_fnv=")
      .hex32(p1.fnv)
      .flush();
  Line()
      .str("flexarm target: systick_ms=")
      .u32(g_ms)
      .str(" ticks_cycling=")
      .u32(g_ticks_cycling)
      .str(" overruns_total=")
      .u32(g_overruns)
      .str(" pass1_ms=")
      .u32(ms1)
      .flush();
  if (!r.started) return 1;
  if (r.faulted) return 3;
  return same ? 0 : 4;
}
