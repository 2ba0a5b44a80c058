#include "flexarm/plant/nodes/emulated_nodes.hpp"

#include <span>

#include "flexarm/hal/units_si.hpp"
#include "flexarm/hal/od_index.hpp"

namespace flexarm::plant::nodes {

namespace co = hal::canopen;
namespace c4 = hal::cia402;
namespace obj = hal::obj;
namespace sdo = hal::sdo;
using hal::CanFrame;
using hal::RxFrame;

namespace {
constexpr std::uint8_t kErrGeneric = 0x01;        // 0x1001 bit 0
constexpr std::uint8_t kErrCommunication = 0x10;  // 0x1001 bit 4
}  // namespace

// ------------------------------------------------------------------ NodeCore
NodeCore::NodeCore(hal::CanPort& port, NodeId node, std::span<const slave::od::Entry> entries)
    : port_(port), node_(node), entries_(entries), dict_(entries, node), sdo_(dict_) {
  hb_.node = node;
}

void NodeCore::reset_dictionary(bool communication_only) {
  if (!communication_only) {
    dict_ = slave::od::Dictionary(entries_, node_);
    return;
  }
  for (const auto& e : entries_) {
    if (e.index >= obj::kCommunicationFirst && e.index <= obj::kCommunicationLast) {
      dict_.set(e.index, e.sub, e.default_value + (e.plus_node ? node_ : 0));
    }
  }
}

NodeCore::NmtResult NodeCore::on_nmt(const CanFrame& f) {
  NmtResult r{};
  co::NmtMessage m{};
  if (!booted() || co::decode_nmt(f, m) != co::DecodeStatus::kOk) return r;
  if (m.node != 0 && m.node != node_) return r;
  r.addressed = true;
  r.command = m.command;
  ++counters_.nmt_commands;
  switch (m.command) {
    case co::NmtCommand::kResetNode:
    case co::NmtCommand::kResetCommunication:
      reset_dictionary(m.command == co::NmtCommand::kResetCommunication);
      hb_ = hal::monitor::HeartbeatProducer{};
      hb_.node = node_;
      nmt_ = NmtState::kBootUp;  // initialising: boot-up at the next poll
      sync_error_reported_ = false;
      if (m.command == co::NmtCommand::kResetNode) {  // application reset: errors gone
        counters_.emcy_dropped += n_deferred_;
        n_deferred_ = 0;
      }
      break;
    default:
      nmt_ = co::apply_nmt(nmt_, m.command);
      send_deferred_emcy();
      break;
  }
  return r;
}

bool NodeCore::emcy_allowed() const {
  return booted() && (nmt_ == NmtState::kPreOperational || nmt_ == NmtState::kOperational);
}

void NodeCore::send_deferred_emcy() {
  if (!emcy_allowed()) return;
  for (std::size_t i = 0; i < n_deferred_; ++i) {
    send(co::encode_emcy(deferred_[i]));
    ++counters_.emcy_sent;
  }
  n_deferred_ = 0;
}

void NodeCore::on_bad_sync(std::uint8_t error_register) {
  if (!emcy_allowed()) return;  // stopped: SYNC is not consumed at all
  ++counters_.bad_syncs;
  if (sync_error_reported_) return;
  sync_error_reported_ = true;
  send_emcy(co::emcy_code::kSyncLength, static_cast<std::uint8_t>(error_register | kErrCommunication));
}

std::optional<sdo::Message> NodeCore::on_sdo(const CanFrame& f) {
  if (!booted() || nmt_ == NmtState::kStopped) return std::nullopt;
  sdo::Message req{};
  const auto st = sdo::decode(f, node_, true, req);
  if (st == co::DecodeStatus::kWrongId) return std::nullopt;
  ++counters_.sdo_requests;
  const auto resp = sdo_.handle(f);
  if (!resp) return std::nullopt;
  send(*resp);
  const bool abort = resp->data[0] == 0x80;
  if (abort) ++counters_.sdo_aborts;
  if (st == co::DecodeStatus::kOk && !abort && req.kind == sdo::Kind::kDownloadRequest) {
    return req;
  }
  return std::nullopt;
}

bool NodeCore::poll_heartbeat(std::uint64_t now_ns) {
  const auto period = static_cast<std::uint64_t>(dict_.get(obj::kProducerHeartbeat, 0)) * co::kNsPerMs;
  if (hb_.booted && period != hb_.period_ns) {
    // 0x1017 written: the next heartbeat one new period after the last one.
    hb_.next_ns = hb_.period_ns == 0 ? now_ns : hb_.next_ns - hb_.period_ns + period;
  }
  hb_.period_ns = period;
  const bool was_booted = hb_.booted;
  const auto f = hb_.poll(nmt_, now_ns);
  if (!was_booted) {
    nmt_ = NmtState::kPreOperational;  // boot-up sent: pre-operational autonomously
    ++counters_.boot_ups;
  }
  if (f) send(*f);
  if (!was_booted) send_deferred_emcy();  // raised before a reset communication
  return !was_booted;
}

void NodeCore::send(const CanFrame& f) {
  port_.send(std::span<const CanFrame>(&f, 1));
  ++counters_.frames_sent;
}

void NodeCore::send_emcy(std::uint16_t code, std::uint8_t error_register) {
  last_emcy_ = co::Emcy{node_, code, error_register, {}};
  dict_.set(obj::kErrorRegister, 0, error_register);
  if (emcy_allowed()) {
    send(co::encode_emcy(last_emcy_));
    ++counters_.emcy_sent;
  } else if (n_deferred_ < deferred_.size()) {
    deferred_[n_deferred_++] = last_emcy_;
    ++counters_.emcy_deferred;
  } else {
    ++counters_.emcy_dropped;
  }
}

// ------------------------------------------------------------------ EmulatedDrive
EmulatedDrive::EmulatedDrive(hal::CanPort& port, NodeId node, const NodeOptions& options)
    : opt_(options), core_(port, node, slave::od::drive_entries()) {
  reset_application();
}

void EmulatedDrive::reset_application() {
  sm_ = c4::DriveStateMachine{};
  latched_ = active_ = 0;
  clamped_ = false;
  error_register_ = 0;
  pdo_length_reported_ = false;
  pdo_too_long_reported_ = false;
  reset_communication();
}

void EmulatedDrive::reset_communication() {
  rpdo_deadline_ = hal::monitor::Deadline{};
  window_ = hal::monitor::SyncWindow{};
  status_timer_ = hal::monitor::EventPdoTimer{};
  status_sent_ = false;
  configure_from_dictionary();
  // 0x1016 (re)configured: monitoring re-arms at the next master heartbeat.
  const auto hb = static_cast<std::uint32_t>(core_.dict().get(obj::kConsumerHeartbeat, 1));
  const auto ms = hb & 0xFFFFu;
  const auto master = static_cast<NodeId>((hb >> 16) & 0x7Fu);
  master_hb_ = hal::monitor::HeartbeatConsumer(master, ms * co::kNsPerMs);
  master_hb_enabled_ = ms != 0 && co::valid_node_id(master);
  mirror();
}

void EmulatedDrive::configure_from_dictionary() {
  const auto& d = core_.dict();
  rpdo_deadline_.timeout_ns =
      static_cast<std::uint64_t>(d.get(obj::rpdo_comm(1), obj::kPdoEventTimerSub)) * co::kNsPerMs;
  sm_.quick_stop_option = static_cast<std::int16_t>(d.get(obj::kQuickStopOption, 0));
  const auto& tp = hal::pdo::kDriveTpdo2;
  status_timer_.inhibit_ns = static_cast<std::uint64_t>(d.get(tp.comm_index(), 3)) * 100 * co::kNsPerUs;
  status_timer_.event_ns = static_cast<std::uint64_t>(d.get(tp.comm_index(), 5)) * co::kNsPerMs;
}

void EmulatedDrive::mirror() {
  auto& d = core_.dict();
  d.set(obj::kStatusword, 0, statusword());
  d.set(obj::kErrorRegister, 0, error_register_);
  d.set(obj::kModesOfOperationDisplay, 0, d.get(obj::kModesOfOperation, 0));
}

bool EmulatedDrive::following() const {
  return core_.operational() && sm_.follows_target() &&
         core_.dict().get(obj::kModesOfOperation, 0) == c4::kModeCyclicSyncTorque;
}

std::int16_t EmulatedDrive::applied_torque_permille() const { return following() ? active_ : std::int16_t{0}; }

double EmulatedDrive::applied_torque_Nm() const { return hal::units::permille_to_torque_Nm(applied_torque_permille()); }

std::uint16_t EmulatedDrive::statusword() const {
  std::uint16_t s = sm_.statusword();
  const bool follow = following();
  if (follow && clamped_) s = static_cast<std::uint16_t>(s | c4::sw::kInternalLimit);
  if (!follow && latched_ != 0) s = static_cast<std::uint16_t>(s | c4::sw::kWarning);
  return s;
}

void EmulatedDrive::after_transition(c4::State before, std::uint64_t now_ns) {
  if (before == sm_.state) return;
  if (before == c4::State::kFault) {  // fault reset (transition 15)
    error_register_ = 0;
    pdo_length_reported_ = false;
    pdo_too_long_reported_ = false;
    core_.send_emcy(co::emcy_code::kNoError, 0);
  }
  if (sm_.state == c4::State::kQuickStopActive || sm_.state == c4::State::kFaultReactionActive) {
    reaction_done_ns_ = now_ns + opt_.reaction_time_ns;
    if (opt_.reaction_time_ns == 0) {
      const c4::State b = sm_.state;
      if (b == c4::State::kQuickStopActive)
        sm_.on_quick_stop_done();
      else
        sm_.on_fault_reaction_done();
      after_transition(b, now_ns);
    }
  }
  mirror();
}

void EmulatedDrive::on_controlword(std::uint16_t cw, std::uint64_t now_ns) {
  const c4::State before = sm_.state;
  sm_.on_controlword(cw);
  core_.dict().set(obj::kControlword, 0, cw);
  after_transition(before, now_ns);
}

void EmulatedDrive::comm_error(std::uint16_t code, std::uint64_t now_ns) {
  error_register_ = static_cast<std::uint8_t>(error_register_ | kErrGeneric | kErrCommunication);
  core_.send_emcy(code, error_register_);
  abort_connection(now_ns);
}

void EmulatedDrive::abort_connection(std::uint64_t now_ns) {
  const c4::State before = sm_.state;
  switch (core_.dict().get(obj::kAbortConnectionOption, 0)) {
    case 1: sm_.on_fault(); break;
    case 2: sm_.state = c4::next_state(sm_.state, c4::Command::kDisableVoltage, sm_.quick_stop_option); break;
    case 3: sm_.state = c4::next_state(sm_.state, c4::Command::kQuickStop, sm_.quick_stop_option); break;
    default: break;  // 0: no action
  }
  after_transition(before, now_ns);
}

bool EmulatedDrive::rpdo_length_ok(CanFrame& f, std::uint8_t mapped_len) {
  if (f.rtr) return false;
  const auto err = static_cast<std::uint8_t>(error_register_ | kErrCommunication);
  if (f.len < mapped_len) {
    if (!pdo_length_reported_) {
      pdo_length_reported_ = true;
      core_.send_emcy(co::emcy_code::kPdoLength, err);
    }
    return false;
  }
  if (f.len > mapped_len) {
    ++core_.counters().rpdo_too_long;
    if (!pdo_too_long_reported_) {
      pdo_too_long_reported_ = true;
      core_.send_emcy(co::emcy_code::kPdoLengthExceeded, err);
    }
    f.len = mapped_len;  // the mapped bytes are processed (CiA 301 allows it, CANopenNode does)
  }
  return true;
}

void EmulatedDrive::on_bad_sync() { core_.on_bad_sync(error_register_); }

void EmulatedDrive::inject_fault(std::uint16_t code, std::uint64_t now_ns) {
  error_register_ = static_cast<std::uint8_t>(error_register_ | kErrGeneric);
  core_.send_emcy(code, error_register_);
  const c4::State before = sm_.state;
  sm_.on_fault();
  after_transition(before, now_ns);
}

void EmulatedDrive::on_frame(const RxFrame& rx, std::uint64_t now_ns) {
  if (!core_.booted()) return;
  const CanFrame& f = rx.frame;
  const co::CobInfo info = co::classify(f.id);
  switch (info.kind) {
    case co::CobKind::kNmt: on_nmt_frame(f, now_ns); return;
    case co::CobKind::kSdoRx:
      if (info.node == node()) on_sdo_frame(f, now_ns);
      return;
    case co::CobKind::kHeartbeat: on_heartbeat_frame(f, now_ns); return;
    case co::CobKind::kRpdo1:
      if (info.node == node() && core_.operational()) on_torque_rpdo(rx, now_ns);
      return;
    case co::CobKind::kRpdo2:
      if (info.node == node() && core_.operational()) on_control_rpdo(f, now_ns);
      return;
    default: return;
  }
}

void EmulatedDrive::on_nmt_frame(const CanFrame& f, std::uint64_t now_ns) {
  const bool was_op = core_.operational();
  const NmtState nmt_before = core_.nmt();
  const auto r = core_.on_nmt(f);
  if (!r.addressed) return;
  // CiA 402 abort connection events: NMT stopped entered, reset communication.
  const bool stop = r.command == co::NmtCommand::kStop && nmt_before != NmtState::kStopped;
  const bool reset_comm = r.command == co::NmtCommand::kResetCommunication;
  if ((stop || reset_comm) && sm_.state == c4::State::kOperationEnabled) {
    if (core_.dict().get(obj::kAbortConnectionOption, 0) == c4::kAbortConnectionFault) {
      error_register_ = static_cast<std::uint8_t>(error_register_ | kErrGeneric | kErrCommunication);
    }
    abort_connection(now_ns);
  }
  if (r.command == co::NmtCommand::kResetNode) {
    reset_application();
    return;
  }
  if (reset_comm) {
    reset_communication();
    return;
  }
  if (!was_op && core_.operational()) {
    status_timer_.sent_once = false;  // announce the statusword at once
    status_timer_.pending = true;
  }
  if (was_op && !core_.operational()) rpdo_deadline_.disarm();
  mirror();
}

void EmulatedDrive::on_sdo_frame(const CanFrame& f, std::uint64_t now_ns) {
  const auto m = core_.on_sdo(f);
  if (!m) return;
  if (m->index == obj::kControlword && m->sub == 0) {
    on_controlword(static_cast<std::uint16_t>(m->data), now_ns);
  } else if (m->index == obj::kTargetTorque && m->sub == 0) {
    latched_ = static_cast<std::int16_t>(core_.dict().get(obj::kTargetTorque, 0));
  } else if (m->index == obj::kConsumerHeartbeat) {
    const auto hb = static_cast<std::uint32_t>(core_.dict().get(obj::kConsumerHeartbeat, 1));
    const auto ms = hb & 0xFFFFu;
    const auto master = static_cast<NodeId>((hb >> 16) & 0x7Fu);
    master_hb_ = hal::monitor::HeartbeatConsumer(master, ms * co::kNsPerMs);
    master_hb_enabled_ = ms != 0 && co::valid_node_id(master);
  }
  configure_from_dictionary();
  mirror();
}

void EmulatedDrive::on_heartbeat_frame(const CanFrame& f, std::uint64_t now_ns) {
  co::Heartbeat h{};
  if (master_hb_enabled_ && co::decode_heartbeat(f, h) == co::DecodeStatus::kOk) {
    master_hb_.on_heartbeat(h, now_ns);
  }
}

void EmulatedDrive::on_torque_rpdo(const RxFrame& rx, std::uint64_t now_ns) {
  auto& cnt = core_.counters();
  CanFrame g = rx.frame;
  hal::pdo::TorqueCommand cmd{};
  if (!rpdo_length_ok(g, hal::pdo::kDriveRpdo1.dlc) || hal::pdo::decode(g, node(), cmd) != co::DecodeStatus::kOk) {
    ++cnt.rpdo_rejected;
    return;
  }
  if (opt_.enforce_sync_window && !window_.in_window(rx.t_ns)) {
    ++cnt.rpdo_late;
    return;
  }
  ++cnt.rpdo_accepted;
  latched_ = cmd.target_torque_permille;
  core_.dict().set(obj::kTargetTorque, 0, latched_);
  rpdo_deadline_.feed(now_ns);
}

void EmulatedDrive::on_control_rpdo(const CanFrame& f, std::uint64_t now_ns) {
  auto& cnt = core_.counters();
  CanFrame g = f;
  hal::pdo::Control c{};
  if (!rpdo_length_ok(g, hal::pdo::kDriveRpdo2.dlc) || hal::pdo::decode(g, node(), c) != co::DecodeStatus::kOk) {
    ++cnt.rpdo_rejected;
    return;
  }
  ++cnt.rpdo_accepted;
  on_controlword(c.controlword, now_ns);
}

void EmulatedDrive::on_sync(const hal::pdo::Feedback& feedback, std::uint64_t rx_t_ns, std::uint8_t counter,
                            std::uint64_t now_ns) {
  (void)now_ns;
  if (!core_.booted()) return;
  window_.on_sync(counter, rx_t_ns);
  ++core_.counters().syncs;
  core_.on_good_sync();
  auto& d = core_.dict();
  if (core_.operational()) {
    core_.send(hal::pdo::encode(node(), feedback));
    ++core_.counters().tpdo_sent;
  }
  d.set(obj::kPositionActual, 0, feedback.position_counts);
  d.set(obj::kVelocityActualScaled, 0, feedback.velocity_lsb);
  d.set(obj::kTorqueActual, 0, feedback.torque_permille);
  // Activate the target latched before this SYNC, clamped to 0x6072.
  auto max = d.get(obj::kMaxTorque, 0);
  if (max > hal::units::kInt16Max) max = hal::units::kInt16Max;
  const std::int64_t t = latched_;
  clamped_ = t > max || t < -max;
  active_ = static_cast<std::int16_t>(t > max ? max : (t < -max ? -max : t));
  mirror();
}

void EmulatedDrive::poll(std::uint64_t now_ns) {
  if (core_.poll_heartbeat(now_ns)) {
    sm_.on_init_complete();  // transition 1: switch on disabled
    mirror();
  }
  if (!core_.booted()) return;
  if (master_hb_enabled_ && master_hb_.deadline.poll(now_ns)) {
    comm_error(co::emcy_code::kHeartbeatError, now_ns);
  }
  if (core_.operational() && rpdo_deadline_.timeout_ns > 0 && rpdo_deadline_.poll(now_ns)) {
    comm_error(co::emcy_code::kRpdoTimeout, now_ns);
  }
  if ((sm_.state == c4::State::kQuickStopActive || sm_.state == c4::State::kFaultReactionActive) &&
      now_ns >= reaction_done_ns_) {
    const c4::State before = sm_.state;
    if (before == c4::State::kQuickStopActive)
      sm_.on_quick_stop_done();
    else
      sm_.on_fault_reaction_done();
    after_transition(before, now_ns);
  }
  mirror();
  if (core_.operational()) {
    const std::uint16_t s = statusword();
    const bool changed = !status_sent_ || s != last_status_sent_;
    if (status_timer_.poll(changed, now_ns)) {
      core_.send(hal::pdo::encode(node(), hal::pdo::Status{s}));
      ++core_.counters().tpdo_sent;
      last_status_sent_ = s;
      status_sent_ = true;
    }
  }
}

// ------------------------------------------------------------------ EmulatedGauge
EmulatedGauge::EmulatedGauge(hal::CanPort& port, NodeId node) : core_(port, node, slave::od::gauge_entries()) {}

void EmulatedGauge::on_frame(const RxFrame& rx, std::uint64_t now_ns) {
  (void)now_ns;
  if (!core_.booted()) return;
  const co::CobInfo info = co::classify(rx.frame.id);
  if (info.kind == co::CobKind::kNmt) {
    core_.on_nmt(rx.frame);
  } else if (info.kind == co::CobKind::kSdoRx && info.node == node()) {
    core_.on_sdo(rx.frame);
  }
}

void EmulatedGauge::on_sync(const hal::pdo::Deflection& d, std::uint64_t now_ns) {
  (void)now_ns;
  if (!core_.booted()) return;
  ++core_.counters().syncs;
  core_.on_good_sync();
  core_.dict().set(obj::kBaseDeflection, 0, d.deflection_lsb);
  const bool fault = d.deflection_lsb == hal::units::kInt32Invalid;
  if (fault != sensor_fault_) {
    sensor_fault_ = fault;
    // Error register 0x1001 bit 0 (generic error) while the reading is invalid.
    core_.send_emcy(fault ? co::emcy_code::kSensor : co::emcy_code::kNoError, fault ? 0x01 : 0x00);
  }
  if (core_.operational()) {
    core_.send(hal::pdo::encode(node(), d));
    ++core_.counters().tpdo_sent;
  }
}

void EmulatedGauge::on_bad_sync() {
  if (core_.booted()) core_.on_bad_sync(static_cast<std::uint8_t>(core_.dict().get(obj::kErrorRegister, 0)));
}

void EmulatedGauge::poll(std::uint64_t now_ns) { core_.poll_heartbeat(now_ns); }

}  // namespace flexarm::plant::nodes
