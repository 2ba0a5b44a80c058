#include "flexarm/hal/canopen_master.hpp"

#include "flexarm/hal/units.hpp"

namespace flexarm::hal::canopen {

namespace {
constexpr std::uint64_t kHbTimeout_ns = kHeartbeatConsumer_ms * kNsPerMs;

/// Heartbeat and EMCY are shared by both device kinds.
bool settled(cia402::Goal g, cia402::State s) {
  switch (g) {
    case cia402::Goal::kEnabled: return s == cia402::State::kOperationEnabled;
    case cia402::Goal::kDisabled: return s == cia402::State::kSwitchOnDisabled;
    case cia402::Goal::kQuickStop: return s == cia402::State::kQuickStopActive || s == cia402::State::kSwitchOnDisabled;
  }
  return false;
}
}  // namespace

// ---------------------------------------------------------------- drive
CanopenJointDrive::CanopenJointDrive(NodeId node) : node_(node), hb_(node, kHbTimeout_ns) {
  feedback_deadline_.timeout_ns = kFeedbackDeadline_ns;
}

bool CanopenJointDrive::on_frame(const RxFrame& rx, const CobInfo& info, const monitor::SyncWindow& window) {
  const CanFrame& f = rx.frame;
  if (info.node != node_) return false;
  DecodeStatus st = DecodeStatus::kWrongId;
  switch (info.kind) {
    case CobKind::kTpdo1: {
      pdo::Feedback fb{};
      st = pdo::decode(f, node_, fb);
      if (st == DecodeStatus::kOk && !window.in_window(rx.t_ns)) {
        ++stats_.late;  // sampled at a SYNC we no longer trust: discard (0x1007)
        return true;
      }
      if (st == DecodeStatus::kOk) {
        st_.position_counts = fb.position_counts;
        st_.velocity_lsb = fb.velocity_lsb;
        st_.torque_permille = fb.torque_permille;
        st_.feedback_t_ns = rx.t_ns;
        st_.has_feedback = true;
        feedback_deadline_.feed(rx.t_ns);
        ++feedback_count_;
      }
      break;
    }
    case CobKind::kTpdo2: {
      pdo::Status s{};
      st = pdo::decode(f, node_, s);
      if (st == DecodeStatus::kOk) {
        st_.statusword = s.statusword;
        st_.state = cia402::decode_statusword(s.statusword);
        st_.status_t_ns = rx.t_ns;
      }
      break;
    }
    case CobKind::kHeartbeat: {
      Heartbeat h{};
      st = decode_heartbeat(f, h);
      if (st == DecodeStatus::kOk) hb_.on_heartbeat(h, rx.t_ns);
      break;
    }
    case CobKind::kEmcy: {
      Emcy e{};
      st = decode_emcy(f, e);
      if (st == DecodeStatus::kOk) {
        last_emcy_ = e;
        ++emcy_count_;
      }
      break;
    }
    case CobKind::kSdoTx: return false;  // SDO responses go to the SDO client
    default: st = DecodeStatus::kWrongId; break;
  }
  count(stats_, st);
  return true;
}

bool CanopenJointDrive::controlword_choice(std::uint64_t now_ns, std::uint16_t& c) {
  const cia402::MasterStateMachine before = sm_;
  c = sm_.next_controlword(st_.state);
  const std::uint64_t since = now_ns - controlword_t_ns_;
  const bool settled_now = settled(sm_.goal, st_.state);
  constexpr std::uint64_t kEventTimer_ns = kStatusEventTimer_ms * kNsPerMs;
  // Quick stop goes out in every batch: the safe state must reach the drive even if an
  // earlier batch was refused (interface down for a moment) or lost.
  const bool due = !controlword_sent_ || c != sent_controlword_ || sm_.goal == cia402::Goal::kQuickStop ||
                   (!settled_now && since >= kControlwordRetry_ns) || since >= kEventTimer_ns;
  // Not due at `since` in [0, quiet): not due for every time in [0, quiet) with the same
  // inputs (the time terms are the only ones that change, and only upwards).
  static_assert(kControlwordRetry_ns <= kEventTimer_ns);
  cw_steady_state_ = !due && sm_ == before ? static_cast<std::uint8_t>(st_.state) : kNotSteady;
  cw_quiet_ns_ = settled_now ? kEventTimer_ns : kControlwordRetry_ns;
  return due;
}

std::size_t CanopenJointDrive::cycle_frames(std::span<CanFrame> out, std::uint64_t now_ns) {
  std::size_t n = 0;
  if (n < out.size()) pdo::encode_into(out[n++], node_, target_);
  std::uint16_t c = 0;
  if (controlword_due(now_ns, c) && n < out.size()) {
    pdo::encode_into(out[n++], node_, pdo::Control{c});
    controlword_sent(c, now_ns);
  }
  return n;
}

// ---------------------------------------------------------------- gauge
CanopenStrainGauge::CanopenStrainGauge(NodeId node) : node_(node), hb_(node, kHbTimeout_ns) {
  deadline_.timeout_ns = kFeedbackDeadline_ns;
}

bool CanopenStrainGauge::on_frame(const RxFrame& rx, const CobInfo& info, const monitor::SyncWindow& window) {
  const CanFrame& f = rx.frame;
  if (info.node != node_) return false;
  DecodeStatus st = DecodeStatus::kWrongId;
  if (info.kind == CobKind::kTpdo1) {
    pdo::Deflection d{};
    st = pdo::decode(f, node_, d);
    if (st == DecodeStatus::kOk && !window.in_window(rx.t_ns)) {
      ++stats_.late;
      return true;
    }
    if (st == DecodeStatus::kOutOfRange) {
      st_.sensor_fault = true;  // the gauge says it has no valid reading
      ++sensor_faults_;
    }
    if (st == DecodeStatus::kOk) {
      st_.deflection_lsb = d.deflection_lsb;
      st_.t_ns = rx.t_ns;
      st_.has_sample = true;
      st_.sensor_fault = false;
      deadline_.feed(rx.t_ns);
      ++sample_count_;
    }
  } else if (info.kind == CobKind::kHeartbeat) {
    Heartbeat h{};
    st = decode_heartbeat(f, h);
    if (st == DecodeStatus::kOk) hb_.on_heartbeat(h, rx.t_ns);
  } else if (info.kind == CobKind::kEmcy) {
    Emcy e{};
    st = decode_emcy(f, e);
    if (st == DecodeStatus::kOk) {
      last_emcy_ = e;
      ++emcy_count_;
    }
  } else if (info.kind == CobKind::kSdoTx) {
    return false;
  }
  count(stats_, st);
  return true;
}

// ---------------------------------------------------------------- master
namespace {
template <std::size_t... I>
std::array<CanopenJointDrive, sizeof...(I)> make_drives(std::index_sequence<I...> /*unused*/) {
  return {CanopenJointDrive{kDriveNodeIds[I]}...};
}
}  // namespace

Master::Master(CanPort& port, std::uint64_t sync_period_ns)
    : port_(port), drives_(make_drives(std::make_index_sequence<kDriveCount>{})) {
  hb_.node = kMasterNodeId;
  sync_.period_ns = sync_period_ns;
  encode_sync_into(sync_tx_[0], Sync{1});
  sync_tx_[1] = encode_heartbeat({kMasterNodeId, NmtState::kBootUp});
  build_commands(cmd_tx_, 0);
}

bool Master::nmt(NmtCommand c, NodeId node) {
  const CanFrame f = encode_nmt({c, node});
  return port_.send({&f, 1}) == 1;
}
bool Master::start_all() { return nmt(NmtCommand::kStart, 0); }

// One table access per frame (route: kind and node slot). A node's synchronous TPDO1,
// most frames of a cycle, is decoded in place by its device's inline fast path
// (on_feedback / on_deflection: the route proved the id); everything else goes the
// general way (on_frame: out of line, as before; docs/cross.md "q9rx").
std::size_t Master::receive() {
  auto& buf = rx_buf_;
  std::size_t total = 0;
  std::uint32_t node_frames = 0;  // added to node_frames_ once per call (< 2^32 frames)
  for (;;) {
    const std::size_t n = port_.receive(buf);
    for (std::size_t i = 0; i < n; ++i) {
      const RxFrame& rx = buf[i];
      const Route r = route(rx.frame.id);
      if (r.kind == CobKind::kTpdo1 && r.slot != 0) {
        const NodeDef& nd = kNodes[r.slot - 1];
        if (nd.role == NodeRole::kDrive)
          drives_[nd.index].on_feedback(rx, window_);
        else
          gauge_.on_deflection(rx, window_);
        ++node_frames;
        continue;
      }
      node_frames += dispatch(rx, r) ? 1U : 0U;
    }
    total += n;
    if (n < buf.size()) break;
  }
  node_frames_ += node_frames;
  return total;
}

bool Master::dispatch(const RxFrame& rx, Route r) {
  const CobKind kind = r.kind;
  if (kind == CobKind::kSync) {
    ++foreign_syncs_;
    return false;
  }
  if (kind == CobKind::kNmt) {
    ++foreign_nmt_;
    NmtMessage m{};
    foreign_nmt_node_ = decode_nmt(rx.frame, m) == DecodeStatus::kOk ? m.node : 0;
    return false;
  }
  if (kind == CobKind::kSdoTx && sdo_.busy()) {
    // An answer to the running transfer goes to the client (which counts it); SDO
    // frames outside a transfer are counted as unknown below.
    if (const auto abort = sdo_.on_frame(rx.frame)) port_.send({&*abort, 1});
    return true;
  }
  // A device claims only frames of its own node id: the route says which one (slot 0:
  // none of the table, no call to the devices that would refuse it).
  bool claimed = false;
  if (r.slot != 0) {
    const NodeDef& nd = kNodes[r.slot - 1];
    const CobInfo info{kind, static_cast<NodeId>(rx.frame.id & 0x7FU)};
    claimed = nd.role == NodeRole::kDrive ? drives_[nd.index].on_frame(rx, info, window_)
                                          : gauge_.on_frame(rx, info, window_);
  }
  if (!claimed) count(unknown_, DecodeStatus::kWrongId);
  return claimed;
}

std::size_t Master::send_sync(std::uint64_t t_ns) {
  // The frames are built (constructor): only the SYNC counter and the heartbeat's state
  // byte change. A heartbeat without a SYNC goes out alone (from sync_tx_[1]).
  const bool sync = sync_.advance(t_ns);
  sync_sent_ = sync;
  std::size_t n = 0;
  if (sync) {
    sync_tx_[0].data[0] = sync_.counter;
    window_.on_sync(sync_.counter, t_ns);
    n = 1;
  }
  if (const auto s = hb_.poll_state(nmt_state_, t_ns)) {
    sync_tx_[1].data[0] = static_cast<std::uint8_t>(*s);
    ++n;
  }
  last_batch_ = n;
  return port_.send(std::span<const CanFrame>(sync_tx_.data() + (sync ? 0 : 1), n));
}

std::size_t Master::send_heartbeat(std::uint64_t t_ns) {
  if (const auto h = hb_.poll(nmt_state_, t_ns)) return port_.send({&*h, 1});
  return 0;
}

void Master::build_commands(CommandFrames& b, std::uint32_t layout) const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < kDriveCount; ++i) {
    pdo::encode_into(b.frames[n++], drives_[i].node(), pdo::TorqueCommand{});
    if (((layout >> i) & 1u) != 0) pdo::encode_into(b.frames[n++], drives_[i].node(), pdo::Control{});
  }
  b.layout = layout;
}

std::size_t Master::send_commands(std::uint64_t t_ns) {
  // The same frames as the drives' cycle_frames, one after the other (the drives do not
  // depend on each other), written into frames that are kept built: only the torques and
  // controlwords change from one cycle to the next while the batch's layout stays.
  std::array<std::uint16_t, kDriveCount> cw{};
  std::uint32_t layout = 0;
#pragma GCC unroll 4
  for (std::size_t i = 0; i < kDriveCount; ++i) {
    if (drives_[i].controlword_due(t_ns, cw[i])) layout |= 1u << i;
  }
  if (layout == 0) {
    // No RPDO2 (the running cycle): the frames of cmd_tx_, built in the constructor.
#pragma GCC unroll 4
    for (std::size_t i = 0; i < kDriveCount; ++i) {
      le::put_i16(cmd_tx_.frames[i].data.data(), drives_[i].target_torque_permille());
    }
    last_batch_ = kDriveCount;
    return port_.send(std::span<const CanFrame>(cmd_tx_.frames.data(), kDriveCount));
  }
  CommandFrames& b = cmd_any_tx_;
  if (b.layout != layout) build_commands(b, layout);
  std::size_t n = 0;
#pragma GCC unroll 4
  for (std::size_t i = 0; i < kDriveCount; ++i) {
    le::put_i16(b.frames[n++].data.data(), drives_[i].target_torque_permille());
    if (((layout >> i) & 1u) != 0) {
      le::put_u16(b.frames[n++].data.data(), cw[i]);
      drives_[i].controlword_sent(cw[i], t_ns);
    }
  }
  last_batch_ = n;
  return port_.send(std::span<const CanFrame>(b.frames.data(), n));
}

bool Master::sdo_download(NodeId node, std::uint16_t index, std::uint8_t sub, std::uint32_t data, std::uint8_t size,
                          std::uint64_t now_ns) {
  const auto f = sdo_.download(node, index, sub, data, size, now_ns);
  return f && port_.send({&*f, 1}) == 1;
}

bool Master::sdo_upload(NodeId node, std::uint16_t index, std::uint8_t sub, std::uint64_t now_ns) {
  const auto f = sdo_.upload(node, index, sub, now_ns);
  return f && port_.send({&*f, 1}) == 1;
}

void Master::sdo_poll(std::uint64_t now_ns) {
  if (const auto f = sdo_.poll(now_ns)) port_.send({&*f, 1});
}

}  // namespace flexarm::hal::canopen
