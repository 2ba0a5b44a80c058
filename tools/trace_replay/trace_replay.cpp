// flexarm-trace-replay: the host replay of a recorded lock-step HIL bus trace.
// fw::LockstepRunner<S> (the lock-step loop of flexarm-ctl) over a hal::TraceCanPort fed
// from the binary trace of tools/trace/candump_to_trace.py; writes every frame the
// controller transmits, one "III#DATA" line each (candump's frame syntax, no timestamp).
// With S = double it must reproduce the frames flexarm-ctl sent when it recorded the trace
// (candump_to_trace.py --tx). docs/cross.md "The whole cycle on two boards".
//
//   flexarm-trace-replay TRACE.fxtr --scalar double|float|fixed [--out FILE] [--hold-s 1]
//                        [--cycles CSV]   (per cycle: phase, law ran, mode, t, torques)
// Exit 0 run completed (no fault), 3 fault, 1 start-up failed / bad trace, 2 usage.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "flexarm/fw/lockstep_runner.hpp"
#include "flexarm/hal/trace_can_port.hpp"

using namespace flexarm;

namespace {

struct Trace {
  std::vector<hal::TraceGroup> groups;
  std::vector<hal::TraceFrame> frames;
};

template <class T> T get(const unsigned char*& p) {
  T v{};
  std::memcpy(&v, p, sizeof v);  // the trace is little endian, as x86-64
  p += sizeof v;
  return v;
}

bool load(const char* path, Trace& t) {
  std::ifstream f(path, std::ios::binary);
  const std::vector<unsigned char> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (b.size() < 16 || std::memcmp(b.data(), "FXTR", 4) != 0) return false;
  const unsigned char* p = b.data() + 4;
  const auto version = get<std::uint16_t>(p);
  (void)get<std::uint16_t>(p);
  const auto ng = get<std::uint32_t>(p);
  const auto nf = get<std::uint32_t>(p);
  if (version != 1 || b.size() != 16 + 8ULL * ng + 12ULL * nf) return false;
  t.groups.resize(ng);
  for (auto& g : t.groups) {
    g.sync = get<std::uint32_t>(p);
    g.tx = get<std::uint16_t>(p);
    g.count = get<std::uint8_t>(p);
    g.flags = get<std::uint8_t>(p);
    if (g.count == 0) return false;
  }
  t.frames.resize(nf);
  for (auto& fr : t.frames) {
    fr.id = get<std::uint16_t>(p);
    fr.len = get<std::uint8_t>(p);
    fr.flags = get<std::uint8_t>(p);
    for (auto& d : fr.data) d = get<std::uint8_t>(p);
    // hal::TraceFrame: a classical frame, data past len zero (the converter pads).
    if (fr.len > fr.data.size()) return false;
    for (std::size_t i = fr.len; i < fr.data.size(); ++i) {
      if (fr.data[i] != 0) return false;
    }
  }
  return true;
}

class FileSink final : public hal::TxSink {
 public:
  explicit FileSink(std::FILE* f) : f_(f) {}
  void transmitted(const hal::CanFrame& fr) override {
    std::fprintf(f_, "%03X#", static_cast<unsigned>(fr.id & 0x7FFu));
    for (std::size_t i = 0; i < fr.len; ++i) std::fprintf(f_, "%02X", fr.data[i]);
    std::fputc('\n', f_);
  }

 private:
  std::FILE* f_;
};

template <class S> int replay(const Trace& tr, std::FILE* out, const fw::LockstepRunConfig& rc, std::FILE* cycles) {
  FileSink sink(out);
  hal::TraceCanPort port(tr.groups, tr.frames, sink);
  fw::CycleConfig<S> cc{};
  cc.lockstep = true;
  std::unique_ptr<fw::LockstepRunner<S>> runner;
  if constexpr (fw::kIsFixed<S>) {
    // As the mps2-an385 image: the estimator designed at compile time (no floating point
    // on the board); check it equals the run-time design of Cycle's other constructor.
    constexpr fw::Estimators<S> est = fw::make_estimators(fw::ArmParams<S>{}, fw::EstimatorParams<S>{});
    const fw::Estimators<S> runtime = fw::make_estimators(cc.arm, cc.estimator);
    if (!runtime.same_constants(est)) {
      std::fprintf(stderr, "flexarm-trace-replay: compile-time estimator design differs from the run-time one\n");
      return 1;
    }
    runner = std::make_unique<fw::LockstepRunner<S>>(port, cc, rc, est);
  } else {
    runner = std::make_unique<fw::LockstepRunner<S>>(port, cc, rc);
  }
  fw::TraceReplayPlatform<hal::TraceCanPort> platform(port);
  if (cycles != nullptr) std::fprintf(cycles, "cycle,phase,law_ran,mode,t_s,tau1_Nm,tau2_Nm,tau3_Nm\n");
  const fw::LockstepRunResult r = runner->run(platform, [&](const fw::CycleReport<S>& rep) {
    if (cycles == nullptr) return;
    std::fprintf(cycles, "%llu,%s,%d,%d,%.6f,%.9g,%.9g,%.9g\n", static_cast<unsigned long long>(rep.cycle),
                 fw::phase_name(rep.phase), rep.law_ran ? 1 : 0, static_cast<int>(rep.out.mode), fw::to_double(rep.t_s),
                 fw::to_double(rep.out.tau_Nm[0]), fw::to_double(rep.out.tau_Nm[1]), fw::to_double(rep.out.tau_Nm[2]));
  });
  std::fprintf(stderr,
               "flexarm-trace-replay: %s, %llu cycles (%llu running), %llu incomplete, fault %s (node %u), "
               "trace groups delivered %zu of %zu\n",
               r.started ? "started" : "start-up failed", static_cast<unsigned long long>(r.cycles),
               static_cast<unsigned long long>(r.run_cycles), static_cast<unsigned long long>(r.incomplete_cycles),
               fw::fault_cause_message(r.fault.cause), r.fault.node, port.groups_delivered(), tr.groups.size());
  if (!r.started) return 1;
  return r.faulted ? 3 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  const char* trace = nullptr;
  std::string scalar = "double";
  const char* out_path = nullptr;
  const char* cycles_path = nullptr;
  fw::LockstepRunConfig rc;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scalar" && i + 1 < argc)
      scalar = argv[++i];
    else if (a == "--out" && i + 1 < argc)
      out_path = argv[++i];
    else if (a == "--cycles" && i + 1 < argc)
      cycles_path = argv[++i];
    else if (a == "--hold-s" && i + 1 < argc)
      rc.hold_s = std::stod(argv[++i]);
    else if (a[0] != '-' && trace == nullptr)
      trace = argv[i];
    else {
      std::fprintf(stderr,
                   "usage: flexarm-trace-replay TRACE.fxtr [--scalar double|float|fixed] [--out FILE] [--cycles CSV] "
                   "[--hold-s S]\n");
      return 2;
    }
  }
  if (trace == nullptr) return 2;
  Trace tr;
  if (!load(trace, tr)) {
    std::fprintf(
        stderr,
        "flexarm-trace-replay: %s: not a version 1 FXTR trace (or a frame with len > 8 or nonzero data past len)\n",
        trace);
    return 1;
  }
  std::FILE* out = out_path != nullptr ? std::fopen(out_path, "w") : stdout;
  if (out == nullptr) return 1;
  std::FILE* cyc = cycles_path != nullptr ? std::fopen(cycles_path, "w") : nullptr;
  int rc_ = 2;
  if (scalar == "double")
    rc_ = replay<double>(tr, out, rc, cyc);
  else if (scalar == "float")
    rc_ = replay<float>(tr, out, rc, cyc);
  else if (scalar == "fixed")
    rc_ = replay<fw::FixedPoint>(tr, out, rc, cyc);
  else
    std::fprintf(stderr, "flexarm-trace-replay: unknown scalar %s\n", scalar.c_str());
  if (out != stdout) std::fclose(out);
  if (cyc != nullptr) std::fclose(cyc);
  return rc_;
}
