// The cycle's fault checks (the "monitor" section of a cycle, docs/cross.md): what the
// nodes and the port say, compared with their counters at enable() and at the cycle's
// begin(), node by node from the node table (hal::canopen::kNodes). The first fault
// found is returned; the cycle (cycle.hpp) enters the safe phase with it. Checked in
// this order: the port (interface down, bus-off, error passive), a refused SYNC, lost
// links or received frames, another master; per node heartbeat loss, a reset or a node
// that left operational, (lock-step) a second TPDO1 for one SYNC; per drive EMCY, CiA 402
// fault, (running) not enabled, feedback missing; the gauge's sensor fault or EMCY and
// (running) its stale data.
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

}  // namespace flexarm::fw
