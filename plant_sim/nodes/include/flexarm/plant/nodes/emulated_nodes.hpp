// Emulated CANopen devices of the flexarm bus (docs/can-protocol.md, the EDS files in
// can_bridge/protocol/): three CiA 402 joint drives (nodes 1-3, cyclic synchronous torque)
// and the base strain gauge (node 4). They speak through a hal::CanPort and take time only
// as arguments, so the same code runs on SocketCAN (flexarm-plant) and in-process over
// MemoryCanPort. The physics is not in here: EmulatedBus (emulated_bus.hpp) samples the
// plant at SYNC and hands each node its measurement.
//
// Heap-free, exception-free: fixed members only. Not copyable (the SDO server refers to
// the node's own dictionary).
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "flexarm/hal/can.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/cia402.hpp"
#include "flexarm/hal/monitor.hpp"
#include "flexarm/canopen_slave/object_dictionary.hpp"
#include "flexarm/canopen_slave/sdo_server.hpp"
#include "flexarm/hal/pdo.hpp"
#include "flexarm/hal/sdo.hpp"

namespace flexarm::plant::nodes {

using hal::canopen::NmtState;
using hal::canopen::NodeId;

/// Behaviour switches shared by the nodes (not in the object dictionary).
struct NodeOptions {
  /// Discard synchronous RPDOs received more than 0x1007 (900 us) after the last SYNC
  /// (by the frames' receive stamps). On in real time; flexarm-plant turns it off in
  /// lock-step, where the physics waits for the controller and "late" means nothing.
  bool enforce_sync_window = true;
  /// Duration of the quick stop / fault reaction (torque is 0 throughout); afterwards
  /// quick stop active -> switch on disabled (0x605A 0..4) and fault reaction -> fault.
  std::uint64_t reaction_time_ns = 10 * hal::canopen::kNsPerMs;
};

/// Counters of one node (never reset, not even by NMT reset).
struct NodeCounters {
  std::uint64_t frames_sent = 0;
  std::uint64_t emcy_sent = 0;
  std::uint64_t sdo_requests = 0;
  std::uint64_t sdo_aborts = 0;    ///< requests answered with an abort
  std::uint64_t nmt_commands = 0;  ///< addressed to this node (or all)
  std::uint64_t syncs = 0;
  std::uint64_t tpdo_sent = 0;
  std::uint64_t rpdo_accepted = 0;
  std::uint64_t rpdo_late = 0;      ///< outside the SYNC window, discarded
  std::uint64_t rpdo_rejected = 0;  ///< too short / RTR / invalid value, discarded
  std::uint64_t rpdo_too_long = 0;  ///< longer than mapped: mapped bytes used (EMCY 0x8220)
  std::uint64_t bad_syncs = 0;      ///< SYNC with a wrong DLC or counter (EMCY 0x8240)
  std::uint64_t boot_ups = 0;
  std::uint64_t emcy_deferred = 0;  ///< raised in NMT stopped / initialising, sent later
  std::uint64_t emcy_dropped = 0;   ///< deferred queue full (kMaxDeferredEmcy), or reset node
};

/// NMT slave, heartbeat producer (0x1017), SDO server and EMCY producer of one node.
class NodeCore {
 public:
  NodeCore(hal::CanPort& port, NodeId node, std::span<const slave::od::Entry> entries);
  NodeCore(const NodeCore&) = delete;
  NodeCore& operator=(const NodeCore&) = delete;
  NodeCore(NodeCore&&) = delete;
  NodeCore& operator=(NodeCore&&) = delete;
  ~NodeCore() = default;

  /// What an NMT frame did to this node.
  struct NmtResult {
    bool addressed = false;
    hal::canopen::NmtCommand command = hal::canopen::NmtCommand::kStart;
  };
  /// NMT frame (0x000) addressed to this node or to all: applies it. Reset node restores
  /// every object's default, reset communication the 0x1000..0x1FFF ones; both re-boot
  /// (boot-up message at the next poll, then pre-operational).
  NmtResult on_nmt(const hal::CanFrame& f);
  /// SDO request (0x600+N) in pre-operational or operational: answers it. Returns the
  /// request when it was a successful download (so the device can apply side effects).
  std::optional<hal::sdo::Message> on_sdo(const hal::CanFrame& f);
  /// Boot-up (first call after construction / reset) and heartbeats. Returns true when
  /// the boot-up message was sent by this call.
  bool poll_heartbeat(std::uint64_t now_ns);
  void send(const hal::CanFrame& f);
  /// EMCY (CiA 301 7.2.7): sent in pre-operational and operational only. Raised in
  /// stopped (or while initialising after a reset communication) it is kept, up to
  /// kMaxDeferredEmcy, and sent when the node is pre-operational or operational again;
  /// 0x1001 is updated at once either way.
  void send_emcy(std::uint16_t code, std::uint8_t error_register);
  /// SYNC consumer: a SYNC with a wrong DLC or counter. EMCY 0x8240 once per run of bad
  /// SYNCs (re-armed by the next good one: a stream of bad ones is one EMCY, not a flood).
  void on_bad_sync(std::uint8_t error_register);
  void on_good_sync() { sync_error_reported_ = false; }
  static constexpr std::size_t kMaxDeferredEmcy = 4;

  [[nodiscard]] NodeId node() const { return node_; }
  [[nodiscard]] NmtState nmt() const { return nmt_; }
  [[nodiscard]] bool booted() const { return hb_.booted; }
  [[nodiscard]] bool operational() const { return booted() && nmt_ == NmtState::kOperational; }
  slave::od::Dictionary& dict() { return dict_; }
  [[nodiscard]] const slave::od::Dictionary& dict() const { return dict_; }
  NodeCounters& counters() { return counters_; }
  [[nodiscard]] const NodeCounters& counters() const { return counters_; }
  [[nodiscard]] const hal::canopen::Emcy& last_emcy() const { return last_emcy_; }

 private:
  void reset_dictionary(bool communication_only);
  void send_deferred_emcy();
  [[nodiscard]] bool emcy_allowed() const;  ///< booted and pre-operational / operational
  hal::CanPort& port_;
  NodeId node_;
  std::span<const slave::od::Entry> entries_;
  slave::od::Dictionary dict_;
  slave::SdoServer sdo_;
  hal::monitor::HeartbeatProducer hb_{};
  NmtState nmt_ = NmtState::kBootUp;  ///< initialising until the boot-up is sent
  hal::canopen::Emcy last_emcy_{};
  std::array<hal::canopen::Emcy, kMaxDeferredEmcy> deferred_{};
  std::size_t n_deferred_ = 0;
  bool sync_error_reported_ = false;
  NodeCounters counters_{};
};

/// CiA 402 joint drive in cyclic synchronous torque mode (nodes 1-3).
///
/// - RPDO1 (target torque, synchronous) is latched on reception and becomes active at the
///   NEXT SYNC, clamped to +-0x6072 max torque (statusword bit 11 "internal limit" while
///   clamped). It is applied only in NMT operational, CiA 402 operation enabled, no halt,
///   0x6060 = 10; otherwise the applied torque is 0 and, while a non-zero target is being
///   refused, statusword bit 7 (warning) is set next to the state bits that say why.
/// - RPDO2 (controlword) drives hal's cia402::DriveStateMachine immediately.
/// - TPDO1 at every SYNC (operational), TPDO2 (statusword) on change with the 0x1801:03
///   inhibit time and every 0x1801:05.
/// - Watchdogs on the time arguments: master heartbeat (0x1016:01, arms at the first
///   heartbeat) -> EMCY 0x8130; RPDO1 deadline (0x1400:05, arms at the first RPDO1 in
///   operational, disarmed outside operational) -> EMCY 0x8250. Either then takes the
///   0x6007 action: 0 none, 1 fault (fault reaction = torque 0 for reaction_time, then
///   fault), 2 disable voltage, 3 quick stop (torque 0, quick stop active, then per
///   0x605A). Error register 0x1001 bit 4 (communication) + bit 0 (generic).
/// - 0x6007 also acts on NMT stop and NMT reset communication (CiA 402 abort connection
///   events; no EMCY: they are commands), but only in operation enabled: an idle drive is
///   not faulted by the master's start-up reset. Reset communication resets 0x1000-0x1FFF
///   and the communication timers only; the CiA 402 state machine, targets and error
///   register keep their values (reset node re-initialises everything).
/// - RPDO length: shorter than mapped -> discarded, EMCY 0x8210; longer -> the mapped
///   bytes are used, EMCY 0x8220 (as CANopenNode). Each code once until a fault reset.
/// - Fault reset (controlword bit 7 rising edge in fault) clears 0x1001 and sends
///   EMCY 0x0000.
class EmulatedDrive {
 public:
  EmulatedDrive(hal::CanPort& port, NodeId node, const NodeOptions& options = {});

  /// Every received frame except SYNC (the bus calls on_sync for those).
  void on_frame(const hal::RxFrame& rx, std::uint64_t now_ns);
  /// SYNC received at rx_t_ns (receive stamp) / now_ns: sends TPDO1 with `feedback`
  /// (operational only), then activates the torque latched before this SYNC.
  void on_sync(const hal::pdo::Feedback& feedback, std::uint64_t rx_t_ns, std::uint8_t counter, std::uint64_t now_ns);
  /// Boot-up, heartbeat, watchdogs, reaction timers, statusword TPDO2.
  void poll(std::uint64_t now_ns);
  /// A device fault (e.g. over current 0x2310): EMCY with `code`, fault reaction, fault.
  void inject_fault(std::uint16_t code, std::uint64_t now_ns);
  /// The node's receive queue lost frames: EMCY 0x8110 (CAN overrun), then the 0x6007
  /// connection-loss action, as for a lost heartbeat or RPDO.
  void on_rx_overflow(std::uint64_t now_ns) { comm_error(hal::canopen::emcy_code::kCanOverrun, now_ns); }
  /// A SYNC with a wrong DLC or counter (ignored for timing): EMCY 0x8240 (NodeCore).
  void on_bad_sync();

  /// The torque the power stage applies right now (per mille of 0x6076; 0 when not
  /// following the target).
  [[nodiscard]] std::int16_t applied_torque_permille() const;
  [[nodiscard]] double applied_torque_Nm() const;
  /// The target latched for the next SYNC (last RPDO1 / SDO 0x6071).
  [[nodiscard]] std::int16_t latched_target_permille() const { return latched_; }
  [[nodiscard]] std::int16_t active_target_permille() const { return active_; }
  [[nodiscard]] std::uint16_t statusword() const;
  /// NMT operational, operation enabled, no halt, 0x6060 = 10.
  [[nodiscard]] bool following() const;
  [[nodiscard]] hal::cia402::State cia402_state() const { return sm_.state; }
  [[nodiscard]] const NodeCore& core() const { return core_; }
  NodeCore& core() { return core_; }
  [[nodiscard]] NodeId node() const { return core_.node(); }

 private:
  void on_controlword(std::uint16_t cw, std::uint64_t now_ns);
  void after_transition(hal::cia402::State before, std::uint64_t now_ns);
  void comm_error(std::uint16_t code, std::uint64_t now_ns);
  /// The 0x6007 action (0 none, 1 fault, 2 disable voltage, 3 quick stop).
  void abort_connection(std::uint64_t now_ns);
  /// RPDO length check: false = discard (too short, RTR); a too-long frame is cut to the
  /// mapped length. EMCY 0x8210 / 0x8220 once each.
  // on_frame's handlers, one per kind of frame.
  void on_nmt_frame(const hal::CanFrame& f, std::uint64_t now_ns);
  void on_sdo_frame(const hal::CanFrame& f, std::uint64_t now_ns);
  void on_heartbeat_frame(const hal::CanFrame& f, std::uint64_t now_ns);
  void on_torque_rpdo(const hal::RxFrame& rx, std::uint64_t now_ns);
  void on_control_rpdo(const hal::CanFrame& f, std::uint64_t now_ns);
  bool rpdo_length_ok(hal::CanFrame& f, std::uint8_t mapped_len);
  void configure_from_dictionary();
  void reset_application();    ///< power-on / NMT reset node: everything
  void reset_communication();  ///< NMT reset communication: timers and monitors only
  void mirror();

  NodeOptions opt_;
  NodeCore core_;
  hal::cia402::DriveStateMachine sm_{};
  hal::monitor::HeartbeatConsumer master_hb_{};
  bool master_hb_enabled_ = false;
  hal::monitor::Deadline rpdo_deadline_{};
  hal::monitor::SyncWindow window_{};
  hal::monitor::EventPdoTimer status_timer_{};
  std::uint16_t last_status_sent_ = 0;
  bool status_sent_ = false;
  std::int16_t latched_ = 0;
  std::int16_t active_ = 0;  ///< clamped to 0x6072
  bool clamped_ = false;
  std::uint64_t reaction_done_ns_ = 0;
  std::uint8_t error_register_ = 0;
  bool pdo_length_reported_ = false;
  bool pdo_too_long_reported_ = false;
};

/// Base strain gauge (node 4): NMT, heartbeat, SDO, TPDO1 deflection at every SYNC.
class EmulatedGauge {
 public:
  EmulatedGauge(hal::CanPort& port, NodeId node = hal::canopen::kGaugeNodeId);
  void on_frame(const hal::RxFrame& rx, std::uint64_t now_ns);
  /// d.deflection_lsb == units::kInt32Invalid (no valid reading, e.g. a NaN deflection):
  /// the TPDO1 carries it, and an EMCY 0x7300 (sensor) goes out once, before it; the
  /// next valid sample clears it with EMCY 0x0000 (docs/can-protocol.md "Gauge sensor
  /// fault").
  void on_sync(const hal::pdo::Deflection& d, std::uint64_t now_ns);
  /// A SYNC with a wrong DLC or counter: EMCY 0x8240 (NodeCore::on_bad_sync).
  void on_bad_sync();
  void poll(std::uint64_t now_ns);
  [[nodiscard]] const NodeCore& core() const { return core_; }
  NodeCore& core() { return core_; }
  [[nodiscard]] NodeId node() const { return core_.node(); }
  [[nodiscard]] bool sensor_fault() const { return sensor_fault_; }

 private:
  NodeCore core_;
  bool sensor_fault_ = false;
};

}  // namespace flexarm::plant::nodes
