// The cycle's fault checks (the "monitor" section of a cycle, docs/cross.md): what the
// nodes and the port say, compared with their counters at enable() and at the cycle's
// begin(), node by node from the node table (hal::canopen::kNodes). The first fault
// found is returned; the cycle (cycle.hpp) enters the safe phase with it. Checked in
// this order: the port (interface down, bus-off, error passive), a refused SYNC, lost
// links or received frames, another master; per node heartbeat loss, a reset or a node
// that left operational, (lock-step) a second TPDO1 for one SYNC; per drive EMCY, CiA 402
// fault, (running) not enabled, feedback missing; the gauge's sensor fault or EMCY and
// (running) its stale data.
//
// The quiet check: the per-node heartbeat, NMT, EMCY, CiA 402 state and gauge sensor
// tests are functions of the devices' heartbeat consumers, EMCY counts and last EMCYs,
// statusword states and sensor-fault counts, of the phase, of the time (the heartbeat
// deadlines) and of what this monitor remembers. After a check that ran them all and
// found nothing they cannot find anything, nor change what the monitor remembers, while
// no such frame reached a device (node_frames() minus the accepted synchronous TPDOs is
// the same), no heartbeat timeout was set, the phase is the same and no heartbeat
// deadline passed (now <= the earliest Deadline::not_expired_until_ns()): such a poll
// runs only the port checks and those of the synchronous feedback, in the same order.
// The feedback deadline tests are skipped when every node's TPDO of this SYNC arrived
// and the SYNC is younger than the deadline. Same fault, node and code as the full check
// of every test in every poll (test CycleMonitor.QuietCheckIsTheFullCheck, docs/cross.md
// "q9mon2").
#pragma once

#include <array>
#include <cstdint>

#include "flexarm/fw/cycle_bus.hpp"
#include "flexarm/fw/cycle_config.hpp"
#include "flexarm/fw/cycle_fault.hpp"
#include "flexarm/hal/can.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/cia402.hpp"

namespace flexarm::fw {

/// What a poll's checks depend on besides the received frames.
struct PollInputs {
  std::uint64_t now_ns = 0;
  CyclePhase phase = CyclePhase::kIdle;
  hal::CanBusState bus = hal::CanBusState::kErrorActive;
  std::uint64_t rx_overflow = 0;
  std::uint64_t link_down = 0;
  friend bool operator==(const PollInputs&, const PollInputs&) = default;
};

/// A fault the monitor found (cause kNone: none).
struct Detected {
  FaultCause cause = FaultCause::kNone;
  std::uint8_t node = 0;
  std::uint16_t emcy_code = 0;
};

/// A bus whose node_frames() counts every frame that can change what the per-node checks
/// read besides the synchronous feedback (heartbeat, EMCY, statusword and sensor-fault
/// frames reach the devices only through its receive()), and that counts the heartbeat
/// timeouts set (hal::canopen::Master): the quiet check needs it.
template <class Bus>
concept CountsDeviceChanges = Bus::kNodeFramesCountDeviceChanges && requires(const Bus& b) {
  { b.heartbeat_timeout_sets() } -> std::convertible_to<std::uint64_t>;
};

/// What the checks compare with (their state between cycles), and the checks.
class CycleMonitor {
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
    quiet_valid_ = false;  // new counters to compare with: the next check runs every test
  }
  /// At begin(): the counters one cycle compares with.
  template <CycleBus Bus> void begin_cycle(const Bus& bus) {
    any_node([&](auto k) {
      feedback_at_begin_[k()] = node_device<k()>(bus).feedback_count();
      return false;
    });
    node_frames_at_begin_ = bus.node_frames();
  }
  /// Frames the nodes sent since begin_cycle().
  template <CycleBus Bus> [[nodiscard]] std::uint64_t node_frames_this_cycle(const Bus& bus) const {
    return bus.node_frames() - node_frames_at_begin_;
  }

  /// Bit kNodes[K].arrival_bit: node K's synchronous TPDO of the SYNC at sync_t_ns arrived.
  template <CycleBus Bus> [[nodiscard]] static std::uint8_t arrived_mask(const Bus& bus, std::uint64_t sync_t_ns) {
    unsigned mask = 0;
    any_node([&](auto k) {
      const auto& s = node_device<k()>(bus).latest();
      if constexpr (kNodes[k()].role == NodeRole::kDrive) {
        if (s.has_feedback && s.feedback_t_ns >= sync_t_ns) mask |= kArrivalBit<k()>;
      } else {
        if (s.has_sample && s.t_ns >= sync_t_ns) mask |= kArrivalBit<k()>;
      }
      return false;
    });
    return static_cast<std::uint8_t>(mask);
  }

  /// The checks of one poll (in: poll_inputs of this poll; sync_ok: this cycle's SYNC went
  /// out; arrived: arrived_mask(bus, sync_t_ns) of this poll, sync_t_ns this cycle's SYNC
  /// time). Updates what the checks remember (operational seen, EMCYs seen). The quiet
  /// check (header): the per-node tests that cannot fire are skipped.
  template <CycleBus Bus, class S>
  [[gnu::always_inline]] inline Detected check(const Bus& bus, const PollInputs& in, bool sync_ok, std::uint8_t arrived,
                                               std::uint64_t sync_t_ns, const CycleConfig<S>& cfg) {
    if (const Detected d = port_checks(bus, in, sync_ok, cfg); d.cause != FaultCause::kNone) return d;
    // Every node's synchronous TPDO of this SYNC came at or after sync_t_ns: no feedback
    // is older than the SYNC's age, so no feedback deadline test can fire.
    const bool fresh =
        arrived == hal::canopen::kAllArrivedMask && hal::age_ns(sync_t_ns, in.now_ns) <= cfg.feedback_deadline_ns;
    if constexpr (CountsDeviceChanges<Bus>) {
      const std::uint64_t changes = device_changes(bus);
      if (quiet_at(in, changes)) return feedback_checks(bus, in, fresh, cfg);
      return changed_checks(bus, in, fresh, cfg, changes);
    } else {
      std::uint64_t until = 0;
      return node_checks(bus, in, fresh, cfg, until);
    }
  }
  /// How a check runs its per-node tests (header).
  enum class CheckPath : std::uint8_t {
    kFull,        ///< every test
    kHeartbeats,  ///< the heartbeat, NMT and duplicate tests and the feedback deadlines
    kQuiet,       ///< the duplicate tests and the feedback deadlines
  };
  /// The path the next check at in takes (tests: how often each is taken).
  template <CycleBus Bus> [[nodiscard]] CheckPath path(const Bus& bus, const PollInputs& in) const {
    if constexpr (CountsDeviceChanges<Bus>) {
      const std::uint64_t changes = device_changes(bus);
      if (quiet_at(in, changes)) return CheckPath::kQuiet;
      return heartbeats_only(in, changes, heartbeats(bus)) ? CheckPath::kHeartbeats : CheckPath::kFull;
    } else {
      return CheckPath::kFull;
    }
  }

 private:
  /// check() after a change (changes: device_changes(bus)) or a heartbeat deadline: the
  /// heartbeat path or every per-node test; remembers what the quiet check compares.
  template <CycleBus Bus, class S>
  [[gnu::noinline]] Detected changed_checks(const Bus& bus, const PollInputs& in, bool fresh, const CycleConfig<S>& cfg,
                                            std::uint64_t changes) {
    const std::uint64_t beats = heartbeats(bus);
    std::uint64_t until = 0;
    Detected d{};
    if (heartbeats_only(in, changes, beats)) {
      // Only heartbeats came (or a heartbeat deadline passed) since a check that found
      // nothing, in the same phase: the drives' and the gauge's EMCY, CiA 402 and sensor
      // tests would find nothing again (header); the heartbeat tests and the feedback
      // deadlines run, in node_checks' order.
      d = heartbeat_checks(bus, in, cfg, until);
      if (d.cause == FaultCause::kNone && !fresh && in.phase == CyclePhase::kRunning) {
        d = feedback_deadlines(bus, in, cfg);
      }
    } else {
      d = node_checks(bus, in, fresh, cfg, until);
    }
    // Quiet from here on only if every per-node test ran (or was known to find nothing)
    // and found nothing.
    quiet_valid_ = d.cause == FaultCause::kNone;
    quiet_changes_ = changes;
    quiet_beats_ = beats;
    quiet_until_ns_ = until;
    quiet_phase_ = in.phase;
    return d;
  }
  /// After a check that found nothing, in the same phase: nothing changed (changes:
  /// device_changes(bus)) and no heartbeat deadline passed.
  [[nodiscard]] bool quiet_at(const PollInputs& in, std::uint64_t changes) const {
    return quiet_valid_ && changes == quiet_changes_ && in.now_ns <= quiet_until_ns_ && in.phase == quiet_phase_;
  }
  /// After a check that found nothing, in the same phase: every change was an accepted
  /// heartbeat (beats: heartbeats(bus)).
  [[nodiscard]] bool heartbeats_only(const PollInputs& in, std::uint64_t changes, std::uint64_t beats) const {
    return quiet_valid_ && in.phase == quiet_phase_ && changes - quiet_changes_ == beats - quiet_beats_;
  }

  /// The port (interface down, bus-off, error passive), a refused SYNC, lost links or
  /// received frames, another master.
  template <CycleBus Bus, class S>
  Detected port_checks(const Bus& bus, const PollInputs& in, bool sync_ok, const CycleConfig<S>& cfg) const {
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
    return {};
  }

  /// Every node: heartbeat and NMT state, (lock-step) one TPDO1 per SYNC (the first
  /// tests of node_checks). until: as node_checks'.
  template <CycleBus Bus, class S>
  Detected heartbeat_checks(const Bus& bus, const PollInputs& in, const CycleConfig<S>& cfg, std::uint64_t& until) {
    const std::uint64_t now = in.now_ns;
    Detected d{};
    const auto found = [&d](FaultCause c, std::uint8_t node) {
      d = {c, node};
      return true;
    };
    std::uint64_t first = ~std::uint64_t{0};  // a local: no store through `until` per node
    any_node([&](auto k) {
      const std::uint8_t node = kNodes[k()].id;
      const auto& dev = node_device<k()>(bus);
      const auto& hb = dev.heartbeat();
      // hb.lost(now) == now > not_expired_until_ns() (test DeadlineNotExpiredUntilIsExpired).
      const std::uint64_t hb_until = hb.deadline.not_expired_until_ns();
      first = hb_until < first ? hb_until : first;
      if (now > hb_until) return found(FaultCause::kHeartbeatLost, node);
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
    });
    until = first;
    return d;
  }

  /// Every per-node test, in the order of the header. until: the earliest time at which
  /// no heartbeat is lost yet (Deadline::not_expired_until_ns of every node; valid when
  /// nothing was found). fresh: no feedback deadline test can fire (check()).
  template <CycleBus Bus, class S>
  Detected node_checks(const Bus& bus, const PollInputs& in, bool fresh, const CycleConfig<S>& cfg,
                       std::uint64_t& until) {
    const std::uint64_t now = in.now_ns;
    Detected d{};
    const auto found = [&d](FaultCause c, std::uint8_t node, std::uint16_t code = 0) {
      d = {c, node, code};
      return true;
    };
    d = heartbeat_checks(bus, in, cfg, until);
    if (d.cause != FaultCause::kNone) return d;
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
              if (!fresh && feedback_late(s.has_feedback, s.feedback_t_ns, now, cfg)) {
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
        if (running && !fresh && feedback_late(gauge.latest().has_sample, gauge.latest().t_ns, now, cfg)) {
          return found(FaultCause::kGaugeStale, node);
        }
      }
      return false;
    });
    return d;
  }

  /// The quiet check's per-node tests: those of the synchronous feedback alone (the
  /// others cannot fire, header), in node_checks' order: (lock-step) one TPDO1 per SYNC,
  /// then (running) the drives' and the gauge's feedback deadlines.
  template <CycleBus Bus, class S>
  Detected feedback_checks(const Bus& bus, const PollInputs& in, bool fresh, const CycleConfig<S>& cfg) const {
    Detected d{};
    if (cfg.lockstep && any_node([&](auto k) {
          if (node_device<k()>(bus).feedback_count() - feedback_at_begin_[k()] <= 1) return false;
          d = {FaultCause::kDuplicateNode, kNodes[k()].id};
          return true;
        })) {
      return d;
    }
    if (fresh || in.phase != CyclePhase::kRunning) return d;
    return feedback_deadlines(bus, in, cfg);
  }
  /// (running) The drives' and the gauge's feedback deadlines, in node_checks' order.
  template <CycleBus Bus, class S>
  static Detected feedback_deadlines(const Bus& bus, const PollInputs& in, const CycleConfig<S>& cfg) {
    Detected d{};
    any_node([&](auto k) {
      const auto& s = node_device<k()>(bus).latest();
      if constexpr (kNodes[k()].role == NodeRole::kDrive) {
        if (!feedback_late(s.has_feedback, s.feedback_t_ns, in.now_ns, cfg)) return false;
        d = {FaultCause::kPdoMissing, kNodes[k()].id};
      } else {
        if (!feedback_late(s.has_sample, s.t_ns, in.now_ns, cfg)) return false;
        d = {FaultCause::kGaugeStale, kNodes[k()].id};
      }
      return true;
    });
    return d;
  }
  /// A drive's feedback or the gauge's sample (has: any yet; t_ns: its time) is missing or
  /// older than the feedback deadline at now_ns.
  template <class S>
  [[nodiscard]] static bool feedback_late(bool has, std::uint64_t t_ns, std::uint64_t now_ns,
                                          const CycleConfig<S>& cfg) {
    return !has || hal::age_ns(t_ns, now_ns) > cfg.feedback_deadline_ns;
  }

  /// What changed a per-node test's input since the last check (header): the frames the
  /// devices claimed other than accepted synchronous TPDOs, plus the heartbeat timeouts
  /// set. Each term only grows, so the sum is unchanged exactly when none of them changed.
  template <CycleBus Bus> [[nodiscard]] static std::uint64_t device_changes(const Bus& bus) {
    std::uint64_t feedback = 0;
    any_node([&](auto k) {
      feedback += node_device<k()>(bus).feedback_count();
      return false;
    });
    return bus.node_frames() - feedback + bus.heartbeat_timeout_sets();
  }
  /// Heartbeats (boot-ups included) the devices accepted: each is one of the frames
  /// device_changes counts.
  template <CycleBus Bus> [[nodiscard]] static std::uint64_t heartbeats(const Bus& bus) {
    std::uint64_t n = 0;
    any_node([&](auto k) {
      n += node_device<k()>(bus).heartbeat().count;
      return false;
    });
    return n;
  }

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
  // The last check that ran every per-node test (quiet check, header): what it saw.
  bool quiet_valid_ = false;  ///< it found nothing (and arm() came before it)
  CyclePhase quiet_phase_ = CyclePhase::kIdle;
  std::uint64_t quiet_until_ns_ = 0;  ///< no heartbeat lost up to this time
  std::uint64_t quiet_changes_ = 0;   ///< device_changes(bus) then
  std::uint64_t quiet_beats_ = 0;     ///< heartbeats(bus) then
};

}  // namespace flexarm::fw
