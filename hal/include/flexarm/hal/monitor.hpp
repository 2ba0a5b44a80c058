// Time monitors on the injected time (ns): deadlines (heartbeat consumer, RPDO event
// timer), the SYNC window, heartbeat producer and event-PDO timing. Nothing sleeps;
// every check is a pure comparison on the time argument.
#pragma once

#include <cstdint>
#include <optional>

#include "flexarm/hal/can.hpp"
#include "flexarm/hal/canopen.hpp"

namespace flexarm::hal::monitor {

/// Expires when no event came for more than timeout_ns. Arms on the first event (CiA 301:
/// heartbeat and RPDO monitoring start with the first reception).
struct Deadline {
  std::uint64_t timeout_ns = 0;
  std::uint64_t last_ns = 0;
  bool armed = false;
  bool reported = false;  ///< the expiry has been reported by poll()

  void feed(std::uint64_t t_ns) {
    last_ns = t_ns;
    armed = true;
    reported = false;
  }
  void disarm() {
    armed = false;
    reported = false;
  }
  [[nodiscard]] bool expired(std::uint64_t now_ns) const {
    return armed && now_ns > last_ns && now_ns - last_ns > timeout_ns;
  }
  /// The last time at which the deadline has not expired: expired(now_ns) is exactly
  /// now_ns > not_expired_until_ns() (UINT64_MAX, never, while disarmed or when
  /// last_ns + timeout_ns does not fit: now_ns - last_ns can then not exceed timeout_ns).
  /// What fw::CycleMonitor's quiet check skips the heartbeat tests until.
  [[nodiscard]] std::uint64_t not_expired_until_ns() const {
    const std::uint64_t until = last_ns + timeout_ns;  // wraps exactly when it does not fit
    return armed && until >= last_ns ? until : ~std::uint64_t{0};
  }
  /// True exactly once per expiry (the event edge, e.g. to send EMCY 0x8250).
  bool poll(std::uint64_t now_ns) {
    if (!expired(now_ns) || reported) return false;
    reported = true;
    return true;
  }
  /// Time since the last event (0 if never armed).
  [[nodiscard]] std::uint64_t age_ns(std::uint64_t now_ns) const {
    return armed && now_ns > last_ns ? now_ns - last_ns : 0;
  }
};

/// Heartbeat consumer for one producer (0x1016 entry).
struct HeartbeatConsumer {
  canopen::NodeId node = 0;
  Deadline deadline{};
  canopen::NmtState state = canopen::NmtState::kBootUp;
  bool seen = false;
  std::uint64_t boot_ups = 0;  ///< boot-up messages seen (a node reset: reconfigure it)
  std::uint64_t count = 0;     ///< heartbeats (boot-ups included) seen

  HeartbeatConsumer() = default;
  HeartbeatConsumer(canopen::NodeId n, std::uint64_t timeout_ns) : node(n) { deadline.timeout_ns = timeout_ns; }
  void on_heartbeat(const canopen::Heartbeat& h, std::uint64_t t_ns) {
    if (h.node != node) return;
    if (h.state == canopen::NmtState::kBootUp) ++boot_ups;
    ++count;
    state = h.state;
    seen = true;
    deadline.feed(t_ns);
  }
  [[nodiscard]] bool lost(std::uint64_t now_ns) const { return deadline.expired(now_ns); }
  [[nodiscard]] bool operational(std::uint64_t now_ns) const {
    return seen && !lost(now_ns) && state == canopen::NmtState::kOperational;
  }
};

/// Synchronous window (0x1007): a synchronous PDO is on time if it arrives within
/// window_ns after the last SYNC; later ones are late (discarded and counted).
struct SyncWindow {
  std::uint64_t window_ns = canopen::kSyncWindow_us * canopen::kNsPerUs;
  std::uint64_t last_sync_ns = 0;
  std::uint8_t last_counter = 0;
  bool have_sync = false;
  std::uint64_t missed_syncs = 0;  ///< gaps in the SYNC counter

  void on_sync(std::uint8_t counter, std::uint64_t t_ns) {
    if (have_sync && counter != 0 && last_counter != 0 && counter != canopen::next_sync_counter(last_counter)) {
      ++missed_syncs;
    }
    last_sync_ns = t_ns;
    last_counter = counter;
    have_sync = true;
  }
  [[nodiscard]] bool in_window(std::uint64_t t_ns) const {
    return have_sync && t_ns >= last_sync_ns && t_ns - last_sync_ns <= window_ns;
  }
};

/// Heartbeat producer (0x1017): boot-up first, then one heartbeat every period.
struct HeartbeatProducer {
  canopen::NodeId node = 0;
  std::uint64_t period_ns = canopen::kHeartbeatProducer_ms * canopen::kNsPerMs;
  std::uint64_t next_ns = 0;
  bool booted = false;

  std::optional<CanFrame> poll(canopen::NmtState state, std::uint64_t now_ns) {
    if (const auto s = poll_state(state, now_ns)) return canopen::encode_heartbeat({node, *s});
    return std::nullopt;
  }
  /// The state the heartbeat due at now_ns announces (boot-up first), if one is due: the
  /// schedule part of poll(), for a sender that keeps its heartbeat frame built and writes
  /// only the state byte (Master::send_sync).
  std::optional<canopen::NmtState> poll_state(canopen::NmtState state, std::uint64_t now_ns) {
    if (!booted) {
      booted = true;
      next_ns = now_ns + period_ns;
      return canopen::NmtState::kBootUp;
    }
    if (now_ns < next_ns || period_ns == 0) return std::nullopt;  // the usual answer first
    const std::uint64_t late_ns = now_ns - next_ns;               // as SyncProducer: no division when on time
    next_ns += late_ns < period_ns ? period_ns : (late_ns / period_ns + 1) * period_ns;
    return state;
  }
};

/// Event-driven TPDO timing (0x18xx:03 inhibit time, 0x18xx:05 event timer): send on
/// change, but not sooner than inhibit after the last one; send anyway every event timer.
struct EventPdoTimer {
  std::uint64_t inhibit_ns = 0;
  std::uint64_t event_ns = 0;  ///< 0: no periodic send
  std::uint64_t last_tx_ns = 0;
  bool sent_once = false;
  bool pending = false;

  /// changed: the mapped data differ from the last sent. True: send now.
  bool poll(bool changed, std::uint64_t now_ns) {
    pending = pending || changed || !sent_once;
    const std::uint64_t since = now_ns - last_tx_ns;
    const bool inhibit_over = !sent_once || since >= inhibit_ns;
    const bool timer_due = sent_once && event_ns != 0 && since >= event_ns;
    if ((pending && inhibit_over) || timer_due) {
      last_tx_ns = now_ns;
      sent_once = true;
      pending = false;
      return true;
    }
    return false;
  }
};

}  // namespace flexarm::hal::monitor
