// fw::CycleMonitor's quiet check against the full check it replaced: the monitor of main
// 06f0451 (ReferenceMonitor below, verbatim: every test in every poll) and fw::CycleMonitor
// on one hal::canopen::Master, fed the same scripted bus histories (every fault kind of
// the fault tests, at random times and in random combinations), must detect the same
// fault, node and EMCY code in every poll. docs/cross.md "q9mon2".
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <iostream>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "flexarm/fw/cycle_bus.hpp"
#include "flexarm/fw/cycle_config.hpp"
#include "flexarm/fw/cycle_fault.hpp"
#include "flexarm/fw/cycle_monitor.hpp"
#include "flexarm/hal/can.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/canopen_master.hpp"
#include "flexarm/hal/cia402.hpp"
#include "flexarm/hal/clock.hpp"
#include "flexarm/hal/joint_drive.hpp"
#include "flexarm/hal/memory_can_port.hpp"
#include "flexarm/hal/monitor.hpp"
#include "flexarm/hal/pdo.hpp"
#include "flexarm/hal/units.hpp"

namespace {

using namespace flexarm;
namespace co = hal::canopen;
namespace pdo = hal::pdo;
namespace cia402 = hal::cia402;
using fw::any_node;
using fw::CycleBus;
using fw::CycleConfig;
using fw::CyclePhase;
using fw::Detected;
using fw::FaultCause;
using fw::kNodeCount;
using fw::kNodes;
using fw::loss_counters;
using fw::node_device;
using fw::NodeRole;
using fw::PollInputs;

constexpr std::uint64_t kMs = co::kNsPerMs;
constexpr std::uint64_t kUs = co::kNsPerUs;

/// fw::CycleMonitor of main 06f0451 (before the quiet check), the reference: every test
/// in every poll.
class ReferenceMonitor {
 public:
  /// At enable(): the counters the whole run compares with.
  template <CycleBus Bus> void arm(const Bus& bus) {
    any_node([&](auto k) {
      const auto& hb = node_device<k()>(bus).heartbeat();
      boot_ups_[k()] = hb.boot_ups;
      heartbeats_[k()] = hb.count;
      return false;
    });
    foreign_ = bus.foreign_syncs() + bus.foreign_nmt();
    foreign_nmt_ = bus.foreign_nmt();
    const hal::CanLossCounters pc = loss_counters(bus);
    rx_overflow_ = pc.rx_overflow;
    link_down_ = pc.link_down_events;
  }
  /// At begin(): the counters one cycle compares with.
  template <CycleBus Bus> void begin_cycle(const Bus& bus) {
    any_node([&](auto k) {
      feedback_at_begin_[k()] = node_device<k()>(bus).feedback_count();
      return false;
    });
    node_frames_at_begin_ = bus.node_frames();
  }
  /// The checks of one poll (in: poll_inputs of this poll; sync_ok: this cycle's SYNC went
  /// out). Updates what the checks remember (operational seen, EMCYs seen).
  template <CycleBus Bus, class S>
  Detected check(const Bus& bus, const PollInputs& in, bool sync_ok, const CycleConfig<S>& cfg) {
    const std::uint64_t now = in.now_ns;
    const hal::CanBusState bs = in.bus;
    if (bs == hal::CanBusState::kInterfaceDown) return {FaultCause::kInterfaceDown};
    if (bs == hal::CanBusState::kBusOff) return {FaultCause::kBusOff};
    if (bs == hal::CanBusState::kErrorPassive && cfg.fault_on_error_passive) return {FaultCause::kBusErrorPassive};
    if (!sync_ok) return {FaultCause::kSendFailed};
    // The counters are compared where they are (no copy of them per check).
    if (in.link_down != link_down_) return {FaultCause::kInterfaceDown};
    if (in.rx_overflow != rx_overflow_) return {FaultCause::kFramesLost};
    if (bus.foreign_syncs() + bus.foreign_nmt() != foreign_) {
      // An NMT command names the node it addressed (e.g. a reset of drive 1).
      const bool nmt = bus.foreign_nmt() != foreign_nmt_;
      return {FaultCause::kForeignMaster, nmt ? static_cast<std::uint8_t>(bus.foreign_nmt_node()) : std::uint8_t{0}};
    }
    Detected d{};
    const auto found = [&d](FaultCause c, std::uint8_t node, std::uint16_t code = 0) {
      d = {c, node, code};
      return true;
    };
    // Every node: heartbeat and NMT state, (lock-step) one TPDO1 per SYNC.
    if (any_node([&](auto k) {
          const std::uint8_t node = kNodes[k()].id;
          const auto& dev = node_device<k()>(bus);
          const auto& hb = dev.heartbeat();
          if (hb.lost(now)) return found(FaultCause::kHeartbeatLost, node);
          // After NMT start (enable()): a boot-up is a reset; a heartbeat that does not say
          // operational, after one that did, means the node was stopped or sent to
          // pre-operational (one sent before the node processed NMT start may still arrive).
          // (op_seen_ first: once set it stays, and the 64-bit compare is skipped.)
          if (!op_seen_[k()] && hb.count != heartbeats_[k()] && hb.state == hal::canopen::NmtState::kOperational) {
            op_seen_[k()] = true;
          }
          const bool reset = hb.boot_ups != boot_ups_[k()];
          const bool left = op_seen_[k()] && hb.state != hal::canopen::NmtState::kOperational;
          if (reset || left) return found(FaultCause::kNodeNotOperational, node);
          if (cfg.lockstep && dev.feedback_count() - feedback_at_begin_[k()] > 1) {
            return found(FaultCause::kDuplicateNode, node);
          }
          return false;
        })) {
      return d;
    }
    const bool stopping = in.phase == CyclePhase::kStopping;
    const bool running = in.phase == CyclePhase::kRunning;
    // The drives: EMCY, CiA 402 state, (running) feedback within the deadline.
    if (any_node([&](auto k) {
          if constexpr (kNodes[k()].role == NodeRole::kDrive) {
            const std::uint8_t node = kNodes[k()].id;
            const auto& dev = node_device<k()>(bus);
            if (dev.emcy_count() != emcy_seen_[k()]) {
              emcy_seen_[k()] = dev.emcy_count();
              const std::uint16_t code = dev.last_emcy().error_code;
              if (code != hal::canopen::emcy_code::kNoError && !stopping) return found(FaultCause::kEmcy, node, code);
            }
            const auto& s = dev.latest();  // state and feedback time: no `usable` needed
            if (s.state == hal::cia402::State::kFault || s.state == hal::cia402::State::kFaultReactionActive) {
              return found(FaultCause::kDriveFault, node);
            }
            if (running) {
              if (s.state != hal::cia402::State::kOperationEnabled) return found(FaultCause::kDriveNotEnabled, node);
              if (!s.has_feedback || hal::age_ns(s.feedback_t_ns, now) > cfg.feedback_deadline_ns) {
                return found(FaultCause::kPdoMissing, node);
              }
            }
          }
          return false;
        })) {
      return d;
    }
    // The gauge: its own report that it has no valid reading (the 0x2100 sensor-fault
    // value or an EMCY, 0x7300 sensor; never replaced by a plausible deflection), then
    // (running) its data within the deadline.
    any_node([&](auto k) {
      if constexpr (kNodes[k()].role == NodeRole::kGauge) {
        const std::uint8_t node = kNodes[k()].id;
        const auto& gauge = node_device<k()>(bus);
        const bool emcy = gauge.emcy_count() != emcy_seen_[k()];
        const bool invalid = gauge.sensor_faults() != gauge_faults_seen_;
        emcy_seen_[k()] = gauge.emcy_count();
        gauge_faults_seen_ = gauge.sensor_faults();
        if (invalid || (emcy && gauge.last_emcy().error_code != hal::canopen::emcy_code::kNoError)) {
          return found(FaultCause::kGaugeSensorFault, node, emcy ? gauge.last_emcy().error_code : std::uint16_t{0});
        }
        if (running) {
          const auto& g = gauge.latest();
          if (!g.has_sample || hal::age_ns(g.t_ns, now) > cfg.feedback_deadline_ns) {
            return found(FaultCause::kGaugeStale, node);
          }
        }
      }
      return false;
    });
    return d;
  }

 private:
  // At arm() (enable()):
  std::array<std::uint64_t, kNodeCount> boot_ups_{};
  std::array<std::uint64_t, kNodeCount> heartbeats_{};
  std::uint64_t foreign_ = 0;
  std::uint64_t foreign_nmt_ = 0;
  std::uint64_t rx_overflow_ = 0;
  std::uint64_t link_down_ = 0;
  // At begin_cycle():
  std::array<std::uint64_t, kNodeCount> feedback_at_begin_{};
  std::uint64_t node_frames_at_begin_ = 0;
  // Seen so far (since construction):
  std::array<bool, kNodeCount> op_seen_{};  ///< an operational heartbeat arrived after enable()
  std::array<std::uint64_t, kNodeCount> emcy_seen_{};
  std::uint64_t gauge_faults_seen_ = 0;
};

/// The two monitors side by side on one master over a memory port.
struct Pair {
  hal::ManualClock clock{};
  hal::MemoryCanPort<1024> port{clock};
  co::Master master{port};
  fw::CycleConfig<double> cfg{};
  ReferenceMonitor full{};
  fw::CycleMonitor quick{};
  fw::CyclePhase phase = fw::CyclePhase::kEnabling;
  bool sync_ok = true;
  std::uint64_t sync_t_ns = 0;
  std::uint64_t polls = 0;
  std::uint64_t quiet_polls = 0;
  std::uint64_t quiet_faults = 0;               ///< faults found by a quiet check (feedback checks)
  std::uint64_t heartbeat_polls = 0;            ///< checks on the heartbeat path
  std::set<fw::FaultCause> heartbeat_causes{};  ///< faults found on it
  std::set<fw::FaultCause> causes{};

  void arm() {
    full.arm(master);
    quick.arm(master);
  }
  void begin(std::uint64_t t_ns) {
    clock.set_ns(t_ns);
    sync_t_ns = t_ns;
    master.send_sync(t_ns);
    sync_ok = master.sync_sent();
    while (port.take_tx()) {
    }
    full.begin_cycle(master);
    quick.begin_cycle(master);
  }
  /// One poll at now_ns: receive, then both checks; false (and a test failure) if they differ.
  bool poll(std::uint64_t now_ns) {
    clock.set_ns(now_ns);
    master.receive();
    fw::PollInputs in{now_ns, phase};
    in.bus = master.bus_state();
    const hal::CanLossCounters pc = master.loss_counters();
    in.rx_overflow = pc.rx_overflow;
    in.link_down = pc.link_down_events;
    const fw::CycleMonitor::CheckPath path = quick.path(master, in);
    const bool quiet = path == fw::CycleMonitor::CheckPath::kQuiet;
    const bool beats = path == fw::CycleMonitor::CheckPath::kHeartbeats;
    const std::uint8_t arrived = sync_ok ? fw::CycleMonitor::arrived_mask(master, sync_t_ns) : std::uint8_t{0};
    const fw::Detected a = full.check(master, in, sync_ok, cfg);
    const fw::Detected b = quick.check(master, in, sync_ok, arrived, sync_t_ns, cfg);
    ++polls;
    if (quiet) ++quiet_polls;
    if (a.cause != fw::FaultCause::kNone) causes.insert(a.cause);
    if (quiet && b.cause != fw::FaultCause::kNone) ++quiet_faults;
    if (beats) ++heartbeat_polls;
    if (beats && b.cause != fw::FaultCause::kNone) heartbeat_causes.insert(b.cause);
    EXPECT_EQ(static_cast<int>(a.cause), static_cast<int>(b.cause)) << "poll " << polls << " t " << now_ns;
    EXPECT_EQ(a.node, b.node) << "poll " << polls;
    EXPECT_EQ(a.emcy_code, b.emcy_code) << "poll " << polls;
    return a.cause == b.cause && a.node == b.node && a.emcy_code == b.emcy_code;
  }
  void inject(const hal::CanFrame& f, std::uint64_t t_ns) { port.inject_at(f, t_ns); }
};

hal::CanFrame status_frame(co::NodeId node, cia402::State s) {
  return pdo::encode(node, pdo::Status{cia402::statusword_bits(s)});
}
hal::CanFrame feedback_frame(co::NodeId node, std::int32_t counts) {
  pdo::Feedback fb{};
  fb.position_counts = counts;
  return pdo::encode(node, fb);
}

/// Every node operational and every drive enabled (a healthy bus), at t_ns.
void heal(Pair& p, std::uint64_t t_ns) {
  for (const auto& n : co::kNodes) {
    p.inject(co::encode_heartbeat({n.id, co::NmtState::kOperational}), t_ns);
    if (n.role == co::NodeRole::kDrive) p.inject(status_frame(n.id, cia402::State::kOperationEnabled), t_ns);
  }
}

TEST(CycleMonitor, DeadlineNotExpiredUntilIsExpired) {
  // expired(now) == now > not_expired_until_ns(), at the edges and where last + timeout
  // does not fit in 64 bits.
  constexpr std::uint64_t kMax = ~std::uint64_t{0};
  const std::array<std::uint64_t, 8> values{0, 1, 2, 250 * kMs, kMax / 2, kMax - 2, kMax - 1, kMax};
  for (const std::uint64_t last : values) {
    for (const std::uint64_t timeout : values) {
      hal::monitor::Deadline d{};
      d.timeout_ns = timeout;
      for (const bool armed : {false, true}) {
        if (armed) d.feed(last);
        const std::uint64_t until = d.not_expired_until_ns();
        for (const std::uint64_t base : values) {
          for (const std::uint64_t now : {base, base + 1, base - 1, until, until + 1, until - 1}) {
            EXPECT_EQ(d.expired(now), now > until) << "last " << last << " timeout " << timeout << " now " << now;
          }
        }
      }
    }
  }
}

TEST(CycleMonitor, HeartbeatDeadlineAtTheSameNanosecond) {
  // A heartbeat at t: no fault at t + timeout (the quiet check skips the test), lost at
  // t + timeout + 1 in both.
  Pair p;
  constexpr std::uint64_t kT = 10 * kMs;
  heal(p, kT);
  p.begin(kT);
  ASSERT_TRUE(p.poll(kT));
  p.arm();
  ASSERT_TRUE(p.poll(kT + 1));
  const std::uint64_t timeout = co::kHeartbeatConsumer_ms * kMs;
  ASSERT_TRUE(p.poll(kT + timeout));
  EXPECT_EQ(p.quiet_polls, 1u);  // the one at kT + timeout
  ASSERT_TRUE(p.poll(kT + timeout + 1));
  EXPECT_EQ(p.quiet_polls, 1u);  // the deadline passed: the full check, which finds it
  EXPECT_TRUE(p.causes.contains(fw::FaultCause::kHeartbeatLost));
}

TEST(CycleMonitor, NewHeartbeatTimeoutIsSeenWithoutAFrame) {
  // set_heartbeat_timeout_ns changes the deadlines with no frame: counted as a change.
  Pair p;
  heal(p, 0);
  p.begin(0);
  p.arm();
  ASSERT_TRUE(p.poll(1));
  ASSERT_TRUE(p.poll(5 * kMs));
  EXPECT_EQ(p.quiet_polls, 1u);
  p.master.set_heartbeat_timeout_ns(2 * kMs);
  ASSERT_TRUE(p.poll(5 * kMs));
  EXPECT_TRUE(p.causes.contains(fw::FaultCause::kHeartbeatLost));
}

/// Random bus histories: cycles of 1 ms with a SYNC, each node's TPDO1 (sometimes missing,
/// late or twice), the nodes' heartbeats every 100 ms, and rare events of every kind.
void random_history(std::uint64_t seed, int cycles) {
  Pair p;
  std::mt19937_64 rng(seed);
  const auto chance = [&rng](double prob) { return std::bernoulli_distribution(prob)(rng); };
  const auto pick = [&rng](std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
  std::uint64_t t = 0;
  heal(p, t);
  p.begin(t);
  p.poll(t);
  p.arm();
  std::array<bool, co::kNodeCount> hb_mute{};
  constexpr std::array<cia402::State, 7> kStates{cia402::State::kOperationEnabled,    cia402::State::kFault,
                                                 cia402::State::kFaultReactionActive, cia402::State::kSwitchedOn,
                                                 cia402::State::kQuickStopActive,     cia402::State::kSwitchOnDisabled,
                                                 cia402::State::kReadyToSwitchOn};
  constexpr std::array<co::NmtState, 4> kNmt{co::NmtState::kOperational, co::NmtState::kPreOperational,
                                             co::NmtState::kStopped, co::NmtState::kBootUp};
  constexpr std::array<std::uint16_t, 4> kEmcy{co::emcy_code::kNoError, 0x2310, 0x7300, 0x8130};
  constexpr std::array<fw::CyclePhase, 3> kPhases{fw::CyclePhase::kEnabling, fw::CyclePhase::kRunning,
                                                  fw::CyclePhase::kStopping};
  p.phase = fw::CyclePhase::kRunning;
  for (int c = 1; c <= cycles; ++c) {
    t += kMs;
    if (chance(0.002)) t += 260 * kMs;  // a pause longer than the heartbeat timeout
    if (p.port.bus_state() != hal::CanBusState::kErrorActive && chance(0.5)) {
      p.port.set_bus_state(hal::CanBusState::kErrorActive);
    }
    if (chance(0.002)) {
      constexpr std::array<hal::CanBusState, 3> kBad{hal::CanBusState::kErrorPassive, hal::CanBusState::kBusOff,
                                                     hal::CanBusState::kInterfaceDown};
      p.port.set_bus_state(kBad[pick(kBad.size())]);
    }
    p.begin(t);
    // This cycle's frames, (time, frame), delivered by the poll whose time has come.
    std::vector<std::pair<std::uint64_t, hal::CanFrame>> frames;
    const auto at = [&](std::uint64_t max_us) { return t + (10 + pick(max_us)) * kUs; };
    for (std::size_t k = 0; k < co::kNodeCount; ++k) {
      const co::NodeDef& n = co::kNodes[k];
      const hal::CanFrame f = n.role == co::NodeRole::kDrive
                                  ? feedback_frame(n.id, static_cast<std::int32_t>(c))
                                  : pdo::encode(n.id, pdo::Deflection{static_cast<std::int32_t>(c)});
      if (!chance(0.01)) frames.emplace_back(at(600), f);
      if (chance(0.005)) frames.emplace_back(at(600), f);        // a second TPDO1
      if (chance(0.002)) frames.emplace_back(t + 950 * kUs, f);  // late: discarded
      if (c % 100 == 0 && !hb_mute[k]) {
        frames.emplace_back(at(800), co::encode_heartbeat({n.id, co::NmtState::kOperational}));
      }
      if (chance(0.002)) frames.emplace_back(at(800), co::encode_heartbeat({n.id, kNmt[pick(kNmt.size())]}));
      if (chance(0.002)) frames.emplace_back(at(800), co::encode_emcy({n.id, kEmcy[pick(kEmcy.size())], 0, {}}));
      if (n.role == co::NodeRole::kDrive && chance(0.003)) {
        frames.emplace_back(at(800), status_frame(n.id, kStates[pick(kStates.size())]));
      }
      if (n.role == co::NodeRole::kGauge && chance(0.002)) {
        frames.emplace_back(at(600), pdo::encode(n.id, pdo::Deflection{hal::units::kInt32Invalid}));
      }
    }
    if (chance(0.001)) frames.emplace_back(at(800), co::encode_sync({0}));
    if (chance(0.001)) frames.emplace_back(at(800), co::encode_nmt({co::NmtCommand::kResetNode, 2}));
    if (chance(0.002)) {
      const std::size_t k = pick(co::kNodeCount);
      hb_mute.at(k) = !hb_mute.at(k);
    }
    if (chance(0.001)) p.master.set_heartbeat_timeout_ns(chance(0.5) ? 30 * kMs : co::kHeartbeatConsumer_ms * kMs);
    if (chance(0.01)) p.phase = kPhases[pick(kPhases.size())];
    if (chance(0.01)) p.cfg.lockstep = !p.cfg.lockstep;
    if (chance(0.005)) p.sync_ok = false;  // as a refused SYNC
    // Polls at 1 to 4 times of the cycle, the last at the frames' latest time or later.
    const std::size_t npolls = 1 + pick(4);
    std::vector<std::uint64_t> times;
    for (std::size_t i = 0; i < npolls; ++i) times.push_back(t + pick(1000) * kUs);
    std::sort(times.begin(), times.end());
    std::sort(frames.begin(), frames.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    std::size_t next = 0;
    for (const std::uint64_t now : times) {
      while (next < frames.size() && frames[next].first <= now) {
        p.inject(frames[next].second, frames[next].first);
        ++next;
      }
      if (!p.poll(now)) return;       // the first difference is enough
      if (chance(0.05)) p.poll(now);  // the same poll again
    }
    // After a fault now and then: the bus healed and the monitors re-armed (as a new run).
    if (chance(0.03)) {
      heal(p, t + 990 * kUs);
      p.poll(t + 995 * kUs);
      p.arm();
    }
  }
  // Every fault kind of the per-node and the port checks came up, and the quiet check
  // ran often and found faults of its own (the feedback checks).
  for (const fw::FaultCause c :
       {fw::FaultCause::kHeartbeatLost, fw::FaultCause::kNodeNotOperational, fw::FaultCause::kDuplicateNode,
        fw::FaultCause::kEmcy, fw::FaultCause::kDriveFault, fw::FaultCause::kDriveNotEnabled,
        fw::FaultCause::kPdoMissing, fw::FaultCause::kGaugeSensorFault, fw::FaultCause::kGaugeStale,
        fw::FaultCause::kForeignMaster, fw::FaultCause::kInterfaceDown, fw::FaultCause::kBusOff,
        fw::FaultCause::kBusErrorPassive, fw::FaultCause::kSendFailed}) {
    EXPECT_TRUE(p.causes.contains(c)) << "seed " << seed << " never saw cause " << static_cast<int>(c);
  }
  std::cout << "seed " << seed << " polls " << p.polls << " quiet " << p.quiet_polls << " quiet_faults "
            << p.quiet_faults << " heartbeat path " << p.heartbeat_polls << '\n';
  EXPECT_GT(p.quiet_polls * 4, p.polls) << "seed " << seed;  // more than a quarter of the polls
  EXPECT_GT(p.quiet_faults, 0u) << "seed " << seed;
  // The heartbeat path ran (the usual heartbeat cycle) and found heartbeat faults itself.
  EXPECT_GT(p.heartbeat_polls * 100, p.polls) << "seed " << seed;
  EXPECT_TRUE(p.heartbeat_causes.contains(fw::FaultCause::kHeartbeatLost) ||
              p.heartbeat_causes.contains(fw::FaultCause::kNodeNotOperational))
      << "seed " << seed;
}

TEST(CycleMonitor, QuietCheckIsTheFullCheck) {
  for (std::uint64_t seed = 1; seed <= 8; ++seed) random_history(seed, 20000);
}

}  // namespace
