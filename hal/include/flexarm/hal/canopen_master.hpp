// The controller's side of the bus: the hal::JointDrive / hal::StrainGauge models over
// CANopen (joint_drive.hpp) and the bus master (NMT master, SYNC producer, heartbeat
// producer and consumer), whose devices are the node table (canopen::kNodes). One cycle:
//   master.send_sync(t)        -- SYNC (when due on the 1 ms grid) + heartbeat (when due)
//   master.receive()           -- drain the port, dispatch frames to the devices (and SDO
//                                 responses to the SDO client)
//   ... the cycle reads drive.latest() / evaluate(now), gauge.latest(), sets target torques ...
//   master.send_commands(t)    -- a torque RPDO1 per drive + any controlword RPDO2, one batch
// Commands sent right after SYNC's feedback are applied by the drives at the next SYNC
// (actuation latency one period). The master models fw::CycleBus (fw/cycle_bus.hpp).
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "flexarm/hal/can.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/cia402.hpp"
#include "flexarm/hal/clock.hpp"
#include "flexarm/hal/joint_drive.hpp"
#include "flexarm/hal/monitor.hpp"
#include "flexarm/hal/pdo.hpp"
#include "flexarm/hal/sdo.hpp"
#include "flexarm/hal/units.hpp"

namespace flexarm::hal::canopen {

/// Master-side deadline for synchronous feedback: 3 missed cycles (same as the drives'
/// RPDO deadline 0x1400:05).
inline constexpr std::uint64_t kFeedbackDeadline_ns = kRpdoDeadline_ms * kNsPerMs;
/// Master resends an unchanged controlword while the drive has not reached the goal.
inline constexpr std::uint64_t kControlwordRetry_ns = 10 * kNsPerMs;

/// A CiA 402 joint drive over CANopen (models hal::JointDrive).
class CanopenJointDrive {
 public:
  explicit CanopenJointDrive(NodeId node);

  bool set_target_torque(std::int16_t torque_permille) { return set_torque(torque_permille); }
  void enable() { sm_.goal = cia402::Goal::kEnabled; }
  void disable() { sm_.goal = cia402::Goal::kDisabled; }
  void quick_stop() { sm_.goal = cia402::Goal::kQuickStop; }
  void set_halt(bool halt) { sm_.halt = halt; }      ///< controlword bit 8; no state change
  void fault_reset() { sm_.request_fault_reset(); }  ///< one rising edge of controlword bit 7 (15)

  /// Offers a received frame; true if it belonged to this drive (accepted or rejected).
  bool on_frame(const RxFrame& rx, const monitor::SyncWindow& window) {
    return on_frame(rx, classify(rx.frame.id), window);
  }
  /// The same with info = classify(rx.frame.id) already known (Master::receive).
  bool on_frame(const RxFrame& rx, const CobInfo& info, const monitor::SyncWindow& window);
  /// Appends this cycle's frames (RPDO1 always, RPDO2 when due) to out; returns count.
  std::size_t cycle_frames(std::span<CanFrame> out, std::uint64_t now_ns);

  [[nodiscard]] NodeId node() const { return node_; }
  [[nodiscard]] const RxStats& stats() const { return stats_; }
  [[nodiscard]] const monitor::HeartbeatConsumer& heartbeat() const { return hb_; }
  [[nodiscard]] std::uint64_t emcy_count() const { return emcy_count_; }
  [[nodiscard]] const Emcy& last_emcy() const { return last_emcy_; }
  /// Feedback TPDO1s accepted so far (lock-step: exactly one per SYNC).
  [[nodiscard]] std::uint64_t feedback_count() const { return feedback_count_; }
  [[nodiscard]] std::int16_t target_torque_permille() const { return target_.target_torque_permille; }
  /// Inline: the cycle calls it several times per cycle, often for one field.
  [[nodiscard]] JointDriveState evaluate(std::uint64_t now_ns) const {
    JointDriveState s = st_;
    s.usable = s.has_feedback && !feedback_deadline_.expired(now_ns) && hb_.operational(now_ns) &&
               s.state == cia402::State::kOperationEnabled;
    return s;
  }
  /// The state as received (no copy, `usable` not evaluated): what the cycle's checks and
  /// its measurement read, several times per cycle.
  [[nodiscard]] const JointDriveState& latest() const { return st_; }
  bool set_torque(std::int16_t torque_permille) {
    const bool valid = torque_permille != units::kInt16Invalid;
    target_.target_torque_permille = valid ? torque_permille : static_cast<std::int16_t>(-units::kInt16Max);
    return valid;
  }

 private:
  friend class Master;  // the heartbeat timeout is set through it (Master::set_heartbeat_timeout_ns)
  /// Heartbeat consumer time for this node (default 0x1016 250 ms).
  void set_heartbeat_timeout_ns(std::uint64_t ns) { hb_.deadline.timeout_ns = ns; }

  NodeId node_;
  pdo::TorqueCommand target_{};
  cia402::MasterStateMachine sm_{};
  JointDriveState st_{};
  monitor::Deadline feedback_deadline_{};
  monitor::HeartbeatConsumer hb_;
  std::uint16_t sent_controlword_ = 0;
  std::uint64_t controlword_t_ns_ = 0;
  bool controlword_sent_ = false;
  RxStats stats_{};
  Emcy last_emcy_{};
  std::uint64_t emcy_count_ = 0;
  std::uint64_t feedback_count_ = 0;
};

/// The base strain gauge over CANopen (models hal::StrainGauge).
class CanopenStrainGauge {
 public:
  explicit CanopenStrainGauge(NodeId node = kGaugeNodeId);
  [[nodiscard]] StrainGaugeState evaluate(std::uint64_t now_ns) const {
    StrainGaugeState s = st_;
    s.usable = s.has_sample && !s.sensor_fault && !deadline_.expired(now_ns) && hb_.operational(now_ns);
    return s;
  }
  [[nodiscard]] const StrainGaugeState& latest() const { return st_; }  ///< as received (see CanopenJointDrive)
  bool on_frame(const RxFrame& rx, const monitor::SyncWindow& window) {
    return on_frame(rx, classify(rx.frame.id), window);
  }
  /// The same with info = classify(rx.frame.id) already known (Master::receive).
  bool on_frame(const RxFrame& rx, const CobInfo& info, const monitor::SyncWindow& window);
  [[nodiscard]] NodeId node() const { return node_; }
  [[nodiscard]] const RxStats& stats() const { return stats_; }
  [[nodiscard]] const monitor::HeartbeatConsumer& heartbeat() const { return hb_; }
  /// Deflection TPDO1s accepted so far (lock-step: exactly one per SYNC).
  [[nodiscard]] std::uint64_t sample_count() const { return sample_count_; }
  [[nodiscard]] std::uint64_t feedback_count() const { return sample_count_; }  ///< = sample_count (MonitoredNode)
  /// TPDO1s carrying the sensor-fault value (units::kInt32Invalid).
  [[nodiscard]] std::uint64_t sensor_faults() const { return sensor_faults_; }
  [[nodiscard]] std::uint64_t emcy_count() const { return emcy_count_; }
  [[nodiscard]] const Emcy& last_emcy() const { return last_emcy_; }

 private:
  friend class Master;  // see CanopenJointDrive
  void set_heartbeat_timeout_ns(std::uint64_t ns) { hb_.deadline.timeout_ns = ns; }

  NodeId node_;
  std::uint64_t sample_count_ = 0;
  std::uint64_t sensor_faults_ = 0;
  std::uint64_t emcy_count_ = 0;
  Emcy last_emcy_{};
  StrainGaugeState st_{};
  monitor::Deadline deadline_{};
  monitor::HeartbeatConsumer hb_;
  RxStats stats_{};
};

static_assert(JointDrive<CanopenJointDrive> && StrainGauge<CanopenStrainGauge>);

/// NMT master + SYNC producer + heartbeat producer; owns the devices of the node table
/// (kNodes: the drives and the gauge).
class Master {
 public:
  /// sync_period_ns: the SYNC producer's period (0x1006; fw::CycleConfig::period_ns). The
  /// master reads no clock: every call that needs the time takes it (t_ns, now_ns).
  explicit Master(CanPort& port, std::uint64_t sync_period_ns = kCyclePeriod_ns);
  /// NMT "start remote node" to all nodes (call once the nodes booted / were configured).
  bool start_all();
  /// NMT command to one node (or 0 = all).
  bool nmt(NmtCommand c, NodeId node);
  /// Drains the port and dispatches every frame; returns how many were received.
  std::size_t receive();
  /// SYNC (if due at t_ns on the period grid) and the master heartbeat (if due), one
  /// batch. Returns frames accepted. sync_sent() tells whether a SYNC went out.
  std::size_t send_sync(std::uint64_t t_ns);
  /// The drives' command frames (RPDO1 per drive + due RPDO2), one batch; frames accepted.
  std::size_t send_commands(std::uint64_t t_ns);
  [[nodiscard]] bool sync_sent() const { return sync_sent_; }
  /// Frames built by the last send_sync / send_commands (the port may have
  /// accepted fewer: the return value).
  [[nodiscard]] std::size_t last_batch_size() const { return last_batch_; }
  /// Only the master heartbeat (boot-up first), when due: start-up before SYNC runs.
  std::size_t send_heartbeat(std::uint64_t t_ns);
  [[nodiscard]] const SyncProducer& sync_producer() const { return sync_; }
  /// NMT state the master announces in its heartbeat (operational by default).
  void set_nmt_state(NmtState s) { nmt_state_ = s; }

  /// SDO client (one expedited transfer at a time). Responses on 0x580+N are routed to
  /// it by receive(); an abort it generates is sent right away.
  bool sdo_download(NodeId node, std::uint16_t index, std::uint8_t sub, std::uint32_t data, std::uint8_t size,
                    std::uint64_t now_ns);
  bool sdo_upload(NodeId node, std::uint16_t index, std::uint8_t sub, std::uint64_t now_ns);
  /// Timeout check of the running transfer (sends the 0x05040000 abort once).
  void sdo_poll(std::uint64_t now_ns);
  [[nodiscard]] const sdo::Client::Result& sdo_result() const { return sdo_.result(); }
  [[nodiscard]] CanPort& port() { return port_; }
  /// The port's bus state and counters (what the cycle's monitors read of the port).
  [[nodiscard]] CanBusState bus_state() { return port_.bus_state(); }
  [[nodiscard]] CanPortCounters port_counters() const { return port_.counters(); }
  /// Only the port's two lost-frame counters (CanPort::loss_counters: no copy of the rest).
  [[nodiscard]] CanLossCounters loss_counters() const { return port_.loss_counters(); }
  /// Heartbeat consumer time of all the devices (0x1016; lock-step runs use a generous one).
  void set_heartbeat_timeout_ns(std::uint64_t ns) {
    for (auto& d : drives_) d.set_heartbeat_timeout_ns(ns);
    gauge_.set_heartbeat_timeout_ns(ns);
    ++heartbeat_timeout_sets_;
  }
  /// set_heartbeat_timeout_ns calls so far: a heartbeat deadline changed without a frame.
  [[nodiscard]] std::uint64_t heartbeat_timeout_sets() const { return heartbeat_timeout_sets_; }
  /// node_frames() counts every frame that reaches a device (receive() is the only way
  /// a device's heartbeat, EMCY, statusword and sensor-fault state changes), so frames
  /// other than accepted synchronous TPDOs are node_frames() minus the devices'
  /// feedback_count(): fw::CycleMonitor's quiet check relies on it (CountsDeviceChanges).
  static constexpr bool kNodeFramesCountDeviceChanges = true;

  [[nodiscard]] CanopenJointDrive& drive(std::size_t i) { return drives_[i]; }
  [[nodiscard]] CanopenStrainGauge& gauge() { return gauge_; }
  [[nodiscard]] const CanopenJointDrive& drive(std::size_t i) const { return drives_[i]; }
  [[nodiscard]] const CanopenStrainGauge& gauge() const { return gauge_; }
  [[nodiscard]] const monitor::SyncWindow& sync_window() const { return window_; }
  [[nodiscard]] const RxStats& unknown() const { return unknown_; }
  /// Frames a device of this bus claimed (drives, gauge, SDO answers): what proves the
  /// nodes are alive, unlike other traffic on the bus.
  [[nodiscard]] std::uint64_t node_frames() const { return node_frames_; }
  /// SYNC (0x080) and NMT (0x000) frames received: this master is the only producer of
  /// both, so each one comes from another master on the bus.
  [[nodiscard]] std::uint64_t foreign_syncs() const { return foreign_syncs_; }
  [[nodiscard]] std::uint64_t foreign_nmt() const { return foreign_nmt_; }
  /// Node the last foreign NMT command addressed (0: all nodes).
  [[nodiscard]] NodeId foreign_nmt_node() const { return foreign_nmt_node_; }

 private:
  CanPort& port_;
  std::array<CanopenJointDrive, kDriveCount> drives_;
  CanopenStrainGauge gauge_;
  SyncProducer sync_{};
  monitor::SyncWindow window_{};
  monitor::HeartbeatProducer hb_{};
  RxStats unknown_{};  ///< frames no device claimed (wrong_id)
  std::uint64_t node_frames_ = 0;
  std::uint64_t heartbeat_timeout_sets_ = 0;
  std::uint64_t foreign_syncs_ = 0;
  std::uint64_t foreign_nmt_ = 0;
  NodeId foreign_nmt_node_ = 0;
  sdo::Client sdo_{};
  NmtState nmt_state_ = NmtState::kOperational;
  bool sync_sent_ = false;
  std::size_t last_batch_ = 0;
  // Frame buffers of receive() and the send_* batches, members so that a call does not
  // zero them (a CanFrame holds 64 data bytes: zeroing 16 RxFrames per receive() was
  // the largest single cost of the cycle on the target, docs/cross.md).
  std::array<RxFrame, 16> rx_buf_{};
  std::array<CanFrame, 1 + 1 + kDriveCount * 2> tx_buf_{};  // SYNC, heartbeat | RPDO1 + RPDO2 per drive
};

}  // namespace flexarm::hal::canopen
