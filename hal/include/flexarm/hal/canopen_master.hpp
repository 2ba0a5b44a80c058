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

#include "flexarm/hal/bytes.hpp"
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

/// monitor::SyncWindow::in_window(t_ns) with one 64-bit subtraction: its borrow is t_ns <
/// last SYNC (the fast paths below; the window's own form compares and subtracts, which
/// needs more registers than the receive loop has). Test `MasterReceive.InWindowIsTheSyncWindows`.
inline bool in_sync_window(const monitor::SyncWindow& w, std::uint64_t t_ns) {
  std::uint64_t since_ns = 0;
  if (!w.have_sync || __builtin_sub_overflow(t_ns, w.last_sync_ns, &since_ns)) return false;
  return since_ns <= w.window_ns;
}

/// A CiA 402 joint drive over CANopen (models hal::JointDrive).
class CanopenJointDrive {
 public:
  explicit CanopenJointDrive(NodeId node);

  bool set_target_torque(std::int16_t torque_permille) { return set_torque(torque_permille); }
  // Each of these ends a steady controlword (controlword_due).
  void enable() { set_goal(cia402::Goal::kEnabled); }
  void disable() { set_goal(cia402::Goal::kDisabled); }
  void quick_stop() { set_goal(cia402::Goal::kQuickStop); }
  void set_halt(bool halt) {  ///< controlword bit 8; no state change
    sm_.halt = halt;
    cw_steady_state_ = kNotSteady;
  }
  void fault_reset() {  ///< one rising edge of controlword bit 7 (15)
    sm_.request_fault_reset();
    cw_steady_state_ = kNotSteady;
  }

  /// Offers a received frame; true if it belonged to this drive (accepted or rejected).
  bool on_frame(const RxFrame& rx, const monitor::SyncWindow& window) {
    return on_frame(rx, classify(rx.frame.id), window);
  }
  /// The same with info = classify(rx.frame.id) already known (Master::receive).
  bool on_frame(const RxFrame& rx, const CobInfo& info, const monitor::SyncWindow& window);
  /// This drive's TPDO1 (the caller knows rx.frame.id == 0x180 + node(): Master::receive's
  /// route), decoded in place: what on_frame does with it (the same checks in the same
  /// order, the same counters; test `MasterReceive.FastPathIsTheGeneralPathOnRandomFrames`).
  [[gnu::noinline]] void on_feedback(const RxFrame& rx, const monitor::SyncWindow& window) {
    const CanFrame& f = rx.frame;
    if (f.rtr) {
      ++stats_.rtr;
      return;
    }
    if (f.len != pdo::kDriveTpdo1.dlc) {
      ++stats_.wrong_len;
      return;
    }
    const std::int16_t v = le::get_i16(&f.data[4]);
    const std::int16_t t = le::get_i16(&f.data[6]);
    if (v == units::kInt16Invalid || t == units::kInt16Invalid) {
      ++stats_.out_of_range;
      return;
    }
    if (!in_sync_window(window, rx.t_ns)) {
      ++stats_.late;  // sampled at a SYNC we no longer trust: discard (0x1007)
      return;
    }
    st_.position_counts = le::get_i32(f.data.data());
    st_.velocity_lsb = v;
    st_.torque_permille = t;
    st_.feedback_t_ns = rx.t_ns;
    st_.has_feedback = true;
    feedback_deadline_.feed(rx.t_ns);
    ++feedback_count_;
    ++stats_.accepted;
  }
  /// Appends this cycle's frames (RPDO1 always, RPDO2 when due) to out; returns count.
  std::size_t cycle_frames(std::span<CanFrame> out, std::uint64_t now_ns);
  /// cycle_frames in two steps, for a sender that keeps the frames built (Master::
  /// send_commands): this cycle's controlword (the CiA 402 choice, made every cycle) in
  /// c, true if its RPDO2 is due; then, once it is in the batch, controlword_sent.
  ///
  /// Steady: the last full choice was "not due" and left the CiA 402 master state machine
  /// as it found it (a fixed point: the same inputs give the same controlword and state).
  /// While nothing it reads changed (the goal, halt and fault reset requests end it; the
  /// drive's reported state is compared) and the time since the last RPDO2 stays below
  /// the first resend deadline, the choice would be the same "not due" with the same
  /// controlword: it is skipped (the running cycle, 99 of every 100 cycles; docs/cross.md
  /// "q9tx"; the differential test ControlwordSteady.*).
  bool controlword_due(std::uint64_t now_ns, std::uint16_t& c) {
    if (static_cast<std::uint8_t>(st_.state) == cw_steady_state_ && now_ns - controlword_t_ns_ < cw_quiet_ns_) {
      c = sent_controlword_;
      return false;
    }
    return controlword_choice(now_ns, c);
  }
  void controlword_sent(std::uint16_t c, std::uint64_t now_ns) {
    sent_controlword_ = c;
    controlword_t_ns_ = now_ns;
    controlword_sent_ = true;
    cw_steady_state_ = kNotSteady;
  }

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
  // The steady controlword (controlword_due): valid for the drive state cw_steady_state_
  // (kNotSteady: no steady controlword; not a cia402::State value, so no reported state
  // equals it), up to cw_quiet_ns_ after controlword_t_ns_.
  static constexpr std::uint8_t kNotSteady = 0xFF;
  static_assert(static_cast<std::uint8_t>(cia402::State::kUnknown) < kNotSteady);
  std::uint8_t cw_steady_state_ = kNotSteady;
  std::uint64_t cw_quiet_ns_ = 0;
  /// The full choice (CiA 402 state machine and resend rules), and whether it is steady.
  bool controlword_choice(std::uint64_t now_ns, std::uint16_t& c);
  void set_goal(cia402::Goal g) {
    sm_.goal = g;
    cw_steady_state_ = kNotSteady;
  }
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
  /// The gauge's TPDO1 (the caller knows rx.frame.id == 0x180 + node()), decoded in
  /// place: what on_frame does with it (see CanopenJointDrive::on_feedback).
  [[gnu::noinline]] void on_deflection(const RxFrame& rx, const monitor::SyncWindow& window) {
    const CanFrame& f = rx.frame;
    if (f.rtr) {
      ++stats_.rtr;
      return;
    }
    if (f.len != pdo::kGaugeTpdo1.dlc) {
      ++stats_.wrong_len;
      return;
    }
    const std::int32_t d = le::get_i32(f.data.data());
    if (d == units::kInt32Invalid) {
      st_.sensor_fault = true;  // the gauge says it has no valid reading
      ++sensor_faults_;
      ++stats_.out_of_range;
      return;
    }
    if (!in_sync_window(window, rx.t_ns)) {
      ++stats_.late;
      return;
    }
    st_.deflection_lsb = d;
    st_.t_ns = rx.t_ns;
    st_.has_sample = true;
    st_.sensor_fault = false;
    deadline_.feed(rx.t_ns);
    ++sample_count_;
    ++stats_.accepted;
  }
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
  /// Every frame but a node's TPDO1: SYNC, NMT, SDO answers, the devices' other objects.
  /// True if it was a node's frame (node_frames: receive() adds them up).
  bool dispatch(const RxFrame& rx, Route r);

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
  /// The transmit frames, kept built: a cycle writes only the bytes that change (the SYNC
  /// counter, the heartbeat's state, the torques and controlwords), docs/cross.md "q9tx".
  /// [0] SYNC (COB-ID 0x080, DLC 1: the producer's counter is never 0), [1] the master
  /// heartbeat (0x700 + kMasterNodeId, DLC 1).
  std::array<CanFrame, 2> sync_tx_{};
  /// The command batch: an RPDO1 per drive, each followed by its RPDO2 where due. layout:
  /// bit i set = drive i's RPDO2 follows its RPDO1; the frames' ids and lengths in the
  /// buffer are those of `layout`. cmd_tx_ holds layout 0 (no RPDO2: the running cycle),
  /// built once; cmd_any_tx_ any other layout, rebuilt when the layout changes.
  struct CommandFrames {
    static constexpr std::uint32_t kNotBuilt = ~std::uint32_t{0};
    std::array<CanFrame, kDriveCount * 2> frames{};
    std::uint32_t layout = kNotBuilt;
  };
  /// b's frames for `layout`, with zero torques and controlwords (send_commands writes them).
  void build_commands(CommandFrames& b, std::uint32_t layout) const;
  CommandFrames cmd_tx_{};
  CommandFrames cmd_any_tx_{};
};

}  // namespace flexarm::hal::canopen
