#include "flexarm/hal/canopen.hpp"

#include "flexarm/hal/bytes.hpp"

namespace flexarm::hal::canopen {

namespace {
CanFrame make(std::uint32_t id, std::uint8_t len) {
  CanFrame f{};
  f.id = id;
  f.len = len;
  return f;
}
/// Common front check for a classical data frame of exact length.
DecodeStatus check(const CanFrame& f, std::uint32_t id, std::uint8_t len) {
  if (f.id != id) return DecodeStatus::kWrongId;
  if (f.rtr) return DecodeStatus::kRtr;
  if (f.len != len) return DecodeStatus::kWrongLen;
  return DecodeStatus::kOk;
}
}  // namespace

// ---- NMT
CanFrame encode_nmt(const NmtMessage& m) {
  CanFrame f = make(cob::kNmt, 2);
  f.data[0] = static_cast<std::uint8_t>(m.command);
  f.data[1] = m.node;
  return f;
}

DecodeStatus decode_nmt(const CanFrame& f, NmtMessage& out) {
  if (const auto st = check(f, cob::kNmt, 2); st != DecodeStatus::kOk) return st;
  const std::uint8_t cs = f.data[0];
  const std::uint8_t node = f.data[1];
  const bool cs_ok = cs == 0x01 || cs == 0x02 || cs == 0x80 || cs == 0x81 || cs == 0x82;
  if (!cs_ok || node > 127) return DecodeStatus::kOutOfRange;
  out.command = static_cast<NmtCommand>(cs);
  out.node = node;
  return DecodeStatus::kOk;
}

NmtState apply_nmt(NmtState s, NmtCommand c) {
  switch (c) {
    case NmtCommand::kStart: return NmtState::kOperational;
    case NmtCommand::kStop: return NmtState::kStopped;
    // Same target state as the resets below, for a different reason: kept apart.
    // NOLINTNEXTLINE(bugprone-branch-clone)
    case NmtCommand::kEnterPreOperational: return NmtState::kPreOperational;
    // Reset node / communication: the node re-initialises, sends its boot-up and enters
    // pre-operational autonomously (CiA 301 Fig. 48, transitions 2, 11, 12).
    case NmtCommand::kResetNode:
    case NmtCommand::kResetCommunication: return NmtState::kPreOperational;
  }
  return s;
}

// ---- heartbeat
CanFrame encode_heartbeat(const Heartbeat& h) {
  CanFrame f = make(cob_id(cob::kHeartbeat, h.node), 1);
  f.data[0] = static_cast<std::uint8_t>(h.state);
  return f;
}

// ---- SYNC
void encode_sync_into(CanFrame& f, const Sync& s) {
  set_classical(f, cob::kSync, s.counter == 0 ? 0 : 1);
  f.data[0] = s.counter;
}
CanFrame encode_sync(const Sync& s) {
  CanFrame f{};
  encode_sync_into(f, s);
  return f;
}

DecodeStatus decode_sync(const CanFrame& f, Sync& out) {
  if (f.id != cob::kSync) return DecodeStatus::kWrongId;
  if (f.rtr) return DecodeStatus::kRtr;
  if (f.len == 0) {
    out.counter = 0;
    return DecodeStatus::kOk;
  }
  if (f.len != 1) return DecodeStatus::kWrongLen;
  if (f.data[0] == 0 || f.data[0] > kSyncCounterOverflow) return DecodeStatus::kOutOfRange;
  out.counter = f.data[0];
  return DecodeStatus::kOk;
}

bool SyncProducer::poll_into(std::uint64_t now_ns, CanFrame& out) {
  if (!advance(now_ns)) return false;
  encode_sync_into(out, Sync{counter});
  return true;
}
std::optional<CanFrame> SyncProducer::poll(std::uint64_t now_ns) {
  CanFrame f{};
  if (!poll_into(now_ns, f)) return std::nullopt;
  return f;
}

// ---- EMCY
CanFrame encode_emcy(const Emcy& e) {
  CanFrame f = make(cob_id(cob::kEmcy, e.node), 8);
  le::put_u16(f.data.data(), e.error_code);
  f.data[2] = e.error_register;
  for (std::size_t i = 0; i < 5; ++i) f.data[3 + i] = e.manufacturer[i];
  return f;
}

}  // namespace flexarm::hal::canopen
