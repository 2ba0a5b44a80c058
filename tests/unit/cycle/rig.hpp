// A controller (fw::Cycle<S> + fw::Startup; Rig = double) against the fake devices on one
// MemoryCanPort and one ManualClock. Heartbeats every 100 ms of the injected time.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "fake_bus.hpp"
#include "flexarm/fw/cycle.hpp"
#include "flexarm/fw/startup.hpp"

namespace flexarm::test {

constexpr std::uint64_t kMs = 1'000'000;
constexpr std::uint64_t kUs = 1'000;

/// Forwards to a MemoryCanPort and records every send() call as one batch.
class RecordingPort final : public hal::CanPort {
 public:
  explicit RecordingPort(hal::MemoryCanPort<1024>& p) : p_(p) {}
  std::size_t send(std::span<const hal::CanFrame> frames) override {
    batches.emplace_back(frames.begin(), frames.end());
    return p_.send(frames);
  }
  std::size_t receive(std::span<hal::RxFrame> out) override { return p_.receive(out); }
  [[nodiscard]] hal::CanBusState bus_state() override { return p_.bus_state(); }
  [[nodiscard]] hal::CanPortCounters counters() const override { return p_.counters(); }
  std::vector<std::vector<hal::CanFrame>> batches;

 private:
  hal::MemoryCanPort<1024>& p_;
};

template <class S> struct RigT {
  hal::ManualClock clock;
  hal::MemoryCanPort<1024> port{clock};
  RecordingPort rec{port};
  FakeBus bus{port, clock};
  fw::CycleConfig<S> cfg{};
  fw::Cycle<S> cycle;
  fw::StartupParams sp{};
  std::uint64_t t = 0;  ///< next slot
  std::uint64_t hb_next = 0;
  std::uint64_t compute_ns = 200 * kUs;  ///< simulated computing time inside a cycle

  explicit RigT(const fw::CycleConfig<S>& c = {}) : cfg(c), cycle(rec, clock, cfg) {
    for (std::size_t i = 0; i < 3; ++i) bus.q[i] = static_cast<double>(cfg.scenario.q0_rad[static_cast<int>(i)]);
  }

  void heartbeats() {
    if (clock.now_ns() >= hb_next) {
      bus.heartbeat_all();
      hb_next = clock.now_ns() + 100 * kMs;
    }
  }
  /// Runs the start-up sequencer to its end (1 ms steps); returns the status.
  fw::Startup::Status startup(fw::Startup& s, int max_steps = 10000) {
    bus.boot_all();
    for (int i = 0; i < max_steps; ++i) {
      heartbeats();
      cycle.master().receive();
      const auto st = s.poll(clock.now_ns());
      bus.process();
      if (st != fw::Startup::Status::kBusy) return st;
      clock.advance_ns(kMs / 4);
    }
    return s.status();
  }
  /// One cycle at slot t: SYNC, fake devices answer, collect, finish after compute_ns.
  const fw::CycleReport<S>& step() {
    clock.set_ns(t);
    heartbeats();
    cycle.begin(t);
    bus.process();
    cycle.poll();
    clock.set_ns(t + compute_ns);
    const auto& r = cycle.finish();
    bus.process();
    t = cycle.next_start_ns();
    return r;
  }
  /// Start-up, enable; returns true when running.
  bool bring_up(int max_cycles = 2000) {
    fw::Startup s(cycle.master(), sp);
    if (startup(s) != fw::Startup::Status::kDone) return false;
    t = (clock.now_ns() / kMs + 1) * kMs;
    cycle.enable();
    for (int i = 0; i < max_cycles; ++i) {
      step();
      if (cycle.phase() == fw::CyclePhase::kRunning) return true;
      if (cycle.phase() == fw::CyclePhase::kSafe) return false;
    }
    return false;
  }
};

using Rig = RigT<double>;

}  // namespace flexarm::test
