// CiA 301 communication objects of the flexarm bus: node ids, COB-IDs of the predefined
// connection set, timing constants, and the codecs for NMT, SYNC, heartbeat and EMCY.
// Heap-free, exception-free, OS-free. PDOs: pdo.hpp; SDO: sdo.hpp; CiA 402: cia402.hpp.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <utility>

#include "flexarm/hal/bytes.hpp"
#include "flexarm/hal/can.hpp"

namespace flexarm::hal::canopen {

// ---------------------------------------------------------------- nodes and COB-IDs
using NodeId = std::uint8_t;  ///< 1..127 (CiA 301 7.2.8.1); 0 addresses all nodes in NMT

/// What a node of the bus is; its PDOs follow from it (pdo::pdos_of, pdo.hpp).
enum class NodeRole : std::uint8_t {
  kDrive,  ///< a joint drive (CiA 402): TPDO1 feedback, TPDO2 statusword, RPDO1 torque, RPDO2 controlword
  kGauge,  ///< the base strain gauge (CiA 301): TPDO1 deflection
};
/// One CAN node of the flexarm bus.
struct NodeDef {
  NodeId id;
  NodeRole role;
  std::uint8_t index;        ///< among the nodes of its role: drive i drives joint i
  std::uint8_t arrival_bit;  ///< its bit in fw::CycleReport::arrived_mask (synchronous TPDO1 of this SYNC in)
};
/// THE node table: every node the master owns, configures at start-up and monitors. The
/// counts, masks and ids below, the master's devices, the start-up configuration and the
/// cycle's per-node checks are derived from it (docs/architecture.md "Where to add").
inline constexpr NodeDef kNodes[] = {
    {1, NodeRole::kDrive, 0, 0},  // joint 1
    {2, NodeRole::kDrive, 1, 1},  // joint 2
    {3, NodeRole::kDrive, 2, 2},  // joint 3
    {4, NodeRole::kGauge, 0, 3},  // base strain gauge
};
inline constexpr std::size_t kNodeCount = sizeof kNodes / sizeof kNodes[0];

constexpr std::size_t count_role(NodeRole r) {
  std::size_t n = 0;
  for (const NodeDef& d : kNodes) n += d.role == r ? 1u : 0u;
  return n;
}
inline constexpr std::size_t kDriveCount = count_role(NodeRole::kDrive);
inline constexpr std::size_t kGaugeCount = count_role(NodeRole::kGauge);
/// The node id of the i-th node of a role (0 if there is none).
constexpr NodeId node_id_of(NodeRole r, std::size_t i) {
  for (const NodeDef& d : kNodes) {
    if (d.role == r && d.index == i) return d.id;
  }
  return 0;
}
/// The arrival bits of all nodes: a cycle with all of them has every synchronous PDO.
constexpr std::uint8_t arrival_mask_all() {
  unsigned m = 0;
  for (const NodeDef& d : kNodes) m |= 1u << d.arrival_bit;
  return static_cast<std::uint8_t>(m);
}
inline constexpr std::uint8_t kAllArrivedMask = arrival_mask_all();
/// The table is consistent: ids valid and distinct, indices 0..n-1 per role, one arrival bit each.
constexpr bool node_table_ok() {
  for (std::size_t a = 0; a < kNodeCount; ++a) {
    if (kNodes[a].id < 1 || kNodes[a].id > 126 || kNodes[a].arrival_bit >= 8) return false;
    if (kNodes[a].index >= count_role(kNodes[a].role)) return false;
    for (std::size_t b = a + 1; b < kNodeCount; ++b) {
      if (kNodes[a].id == kNodes[b].id || kNodes[a].arrival_bit == kNodes[b].arrival_bit) return false;
      if (kNodes[a].role == kNodes[b].role && kNodes[a].index == kNodes[b].index) return false;
    }
  }
  return true;
}
static_assert(node_table_ok(), "kNodes: ids 1..126 distinct, per-role indices 0..n-1, distinct arrival bits < 8");
static_assert(kGaugeCount == 1, "the cycle's base estimator reads one gauge");

template <std::size_t... I> constexpr std::array<NodeId, sizeof...(I)> drive_ids(std::index_sequence<I...> /*unused*/) {
  return {node_id_of(NodeRole::kDrive, I)...};
}
inline constexpr std::array<NodeId, kDriveCount> kDriveNodeIds =
    drive_ids(std::make_index_sequence<kDriveCount>{});                  ///< joint 1..n drives (CiA 402)
inline constexpr NodeId kGaugeNodeId = node_id_of(NodeRole::kGauge, 0);  ///< base strain gauge (CiA 301)
/// Node id -> its position in kNodes plus one (0: not a node of the table); the
/// master's receive path looks a frame's device up here.
inline constexpr std::array<std::uint8_t, 128> kNodeSlot = [] {
  std::array<std::uint8_t, 128> t{};
  for (std::size_t k = 0; k < kNodeCount; ++k) t[kNodes[k].id] = static_cast<std::uint8_t>(k + 1);
  return t;
}();
/// The controller's own node id: NMT master, SYNC producer, heartbeat producer 0x77F.
inline constexpr NodeId kMasterNodeId = 127;

constexpr bool valid_node_id(unsigned n) { return n >= 1 && n <= 127; }

/// Function codes (COB-ID base) of the predefined connection set, CiA 301 7.3.5.
namespace cob {
inline constexpr std::uint32_t kNmt = 0x000;
inline constexpr std::uint32_t kSync = 0x080;
inline constexpr std::uint32_t kEmcy = 0x080;  ///< + node id
inline constexpr std::uint32_t kTpdo1 = 0x180;
inline constexpr std::uint32_t kRpdo1 = 0x200;
inline constexpr std::uint32_t kTpdo2 = 0x280;
inline constexpr std::uint32_t kRpdo2 = 0x300;
inline constexpr std::uint32_t kTpdo3 = 0x380;
inline constexpr std::uint32_t kRpdo3 = 0x400;
inline constexpr std::uint32_t kTpdo4 = 0x480;
inline constexpr std::uint32_t kRpdo4 = 0x500;
inline constexpr std::uint32_t kSdoTx = 0x580;  ///< server -> client, + node id
inline constexpr std::uint32_t kSdoRx = 0x600;  ///< client -> server, + node id
inline constexpr std::uint32_t kHeartbeat = 0x700;
inline constexpr std::uint32_t kMaxStdId = 0x7FF;
}  // namespace cob

constexpr std::uint32_t cob_id(std::uint32_t function_base, NodeId node) { return function_base + node; }

/// Which communication object a received COB-ID is (predefined connection set).
enum class CobKind : std::uint8_t {
  kUnknown,
  kNmt,
  kSync,
  kEmcy,
  kTpdo1,
  kRpdo1,
  kTpdo2,
  kRpdo2,
  kTpdo3,
  kRpdo3,
  kTpdo4,
  kRpdo4,
  kSdoTx,
  kSdoRx,
  kHeartbeat,
};
struct CobInfo {
  CobKind kind = CobKind::kUnknown;
  NodeId node = 0;  ///< 0 for NMT and SYNC
};
/// The object of a node-addressed function code (id & 0x780, node id != 0) in the
/// predefined connection set; kUnknown for the codes it does not define.
constexpr CobKind function_kind(std::uint32_t base) {
  switch (base) {
    case cob::kEmcy: return CobKind::kEmcy;
    case cob::kTpdo1: return CobKind::kTpdo1;
    case cob::kRpdo1: return CobKind::kRpdo1;
    case cob::kTpdo2: return CobKind::kTpdo2;
    case cob::kRpdo2: return CobKind::kRpdo2;
    case cob::kTpdo3: return CobKind::kTpdo3;
    case cob::kRpdo3: return CobKind::kRpdo3;
    case cob::kTpdo4: return CobKind::kTpdo4;
    case cob::kRpdo4: return CobKind::kRpdo4;
    case cob::kSdoTx: return CobKind::kSdoTx;
    case cob::kSdoRx: return CobKind::kSdoRx;
    case cob::kHeartbeat: return CobKind::kHeartbeat;
    default: return CobKind::kUnknown;
  }
}
/// function_kind of the 16 function codes, by id >> 7: one load per frame instead of the
/// switch's compare chain (the master classifies every frame it receives).
constexpr std::array<CobKind, 16> function_kind_table() {
  std::array<CobKind, 16> t{};
  for (std::size_t f = 0; f < t.size(); ++f) t[f] = function_kind(static_cast<std::uint32_t>(f) << 7U);
  return t;
}
inline constexpr std::array<CobKind, 16> kFunctionKinds = function_kind_table();
/// Classifies an 11-bit identifier. Ids outside the predefined set (or > 0x7FF, or node 0
/// for node-addressed objects) give kUnknown. Inline: the master classifies every frame.
constexpr CobInfo classify(std::uint32_t id) {
  if (id > cob::kMaxStdId) return {};
  if (id == cob::kNmt) return {CobKind::kNmt, 0};
  if (id == cob::kSync) return {CobKind::kSync, 0};
  const auto node = static_cast<NodeId>(id & 0x7Fu);
  if (node == 0) return {};
  const CobKind kind = kFunctionKinds[id >> 7U];
  if (kind == CobKind::kUnknown) return {};
  return {kind, node};
}

/// classify and the node table in one load per frame (the master's receive path): for
/// every 11-bit id, classify(id).kind in the low 4 bits and kNodeSlot of its node (0:
/// not a node of the table, or not a node-addressed object) in the high 4 bits. 2 KiB of
/// constant data instead of classify's compare chain and a second table access. Test
/// `Cob.RouteOfEveryIdIsClassifyAndTheNodeSlot`.
inline constexpr std::size_t kRouteKindBits = 4;
inline constexpr std::uint8_t kRouteKindMask = (1U << kRouteKindBits) - 1U;
static_assert(static_cast<unsigned>(CobKind::kHeartbeat) <= kRouteKindMask && kNodeCount < 16);
inline constexpr std::array<std::uint8_t, cob::kMaxStdId + 1> kRoutes = [] {
  std::array<std::uint8_t, cob::kMaxStdId + 1> t{};
  for (std::uint32_t id = 0; id <= cob::kMaxStdId; ++id) {
    const CobInfo info = classify(id);
    const unsigned slot = info.node != 0 ? kNodeSlot[info.node & 0x7FU] : 0U;
    t[id] = static_cast<std::uint8_t>(static_cast<unsigned>(info.kind) | (slot << kRouteKindBits));
  }
  return t;
}();
/// A frame's route: kind and node slot (kRoutes; ids above 0x7FF are kUnknown, slot 0).
struct Route {
  CobKind kind = CobKind::kUnknown;
  std::uint8_t slot = 0;  ///< position in kNodes plus one; 0: no device of the table
};
constexpr Route route(std::uint32_t id) {
  const std::uint8_t r = id <= cob::kMaxStdId ? kRoutes[id] : std::uint8_t{0};
  return {static_cast<CobKind>(r & kRouteKindMask), static_cast<std::uint8_t>(r >> kRouteKindBits)};
}

// ---------------------------------------------------------------- timing (one place)
inline constexpr std::uint32_t kCyclePeriod_us = 1000;       ///< 0x1006, 1 kHz control cycle
inline constexpr std::uint32_t kSyncWindow_us = 900;         ///< 0x1007, synchronous window
inline constexpr std::uint8_t kSyncCounterOverflow = 240;    ///< 0x1019 (counter 1..240)
inline constexpr std::uint16_t kHeartbeatProducer_ms = 100;  ///< 0x1017, every node
inline constexpr std::uint16_t kHeartbeatConsumer_ms = 250;  ///< 0x1016, 2.5 periods
inline constexpr std::uint16_t kRpdoDeadline_ms = 3;         ///< 0x1400:05 on the drives; 3 cycles
inline constexpr std::uint16_t kStatusInhibit_100us = 100;   ///< 0x1801:03, 10 ms
inline constexpr std::uint16_t kStatusEventTimer_ms = 100;   ///< 0x1801:05, refresh
inline constexpr std::uint32_t kSdoTimeout_ms = 50;          ///< client-side SDO timeout

inline constexpr std::uint64_t kNsPerUs = 1000;
inline constexpr std::uint64_t kNsPerMs = 1000000;
/// The control period in the other units: derived from kCyclePeriod_us, the one source
/// (division: 1000 / 1e6 is the double nearest 1e-3, as the literal).
inline constexpr std::uint64_t kCyclePeriod_ns = std::uint64_t{kCyclePeriod_us} * 1000;
inline constexpr double kCyclePeriod_s = static_cast<double>(kCyclePeriod_us) / 1e6;

// ---------------------------------------------------------------- decode status
/// Why a frame was not accepted. Every decoder returns one; never crashes on any input.
enum class DecodeStatus : std::uint8_t {
  kOk = 0,
  kWrongId,     ///< COB-ID is not the one this decoder handles
  kWrongLen,    ///< DLC does not match the object (CiA 301: PDO length error)
  kRtr,         ///< remote frame where data was expected
  kOutOfRange,  ///< a field holds a value the object does not define
  kCount_,
};
/// Rejection counters, one per reason; kept by every receiver.
struct RxStats {
  std::uint64_t accepted = 0;
  std::uint64_t wrong_id = 0;
  std::uint64_t wrong_len = 0;
  std::uint64_t rtr = 0;
  std::uint64_t out_of_range = 0;
  std::uint64_t late = 0;  ///< synchronous PDO outside the SYNC window (0x1007)
  [[nodiscard]] std::uint64_t rejected() const { return wrong_id + wrong_len + rtr + out_of_range + late; }
};
/// Inline: called for every received frame.
constexpr void count(RxStats& s, DecodeStatus st) {
  switch (st) {
    case DecodeStatus::kOk: ++s.accepted; break;
    case DecodeStatus::kWrongId: ++s.wrong_id; break;
    case DecodeStatus::kWrongLen: ++s.wrong_len; break;
    case DecodeStatus::kRtr: ++s.rtr; break;
    case DecodeStatus::kOutOfRange: ++s.out_of_range; break;
    case DecodeStatus::kCount_: break;
  }
}

// ---------------------------------------------------------------- NMT (CiA 301 7.2.8.3.1)
enum class NmtCommand : std::uint8_t {
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82,
};
struct NmtMessage {
  NmtCommand command = NmtCommand::kStart;
  NodeId node = 0;  ///< 0: all nodes
  friend bool operator==(const NmtMessage&, const NmtMessage&) = default;
};
/// COB-ID 0x000, DLC 2: [command specifier, node id].
CanFrame encode_nmt(const NmtMessage& m);
DecodeStatus decode_nmt(const CanFrame& f, NmtMessage& out);

// ---------------------------------------------------------------- NMT state / heartbeat
/// NMT state as carried in the heartbeat byte (CiA 301 7.2.8.3.2.2), bit 7 (toggle) 0.
enum class NmtState : std::uint8_t {
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
};
struct Heartbeat {
  NodeId node = 0;
  NmtState state = NmtState::kBootUp;
  friend bool operator==(const Heartbeat&, const Heartbeat&) = default;
};
/// COB-ID 0x700 + node, DLC 1: [state].
CanFrame encode_heartbeat(const Heartbeat& h);
/// Inline: the master decodes every node's heartbeat (four frames every 100 ms cycle).
constexpr DecodeStatus decode_heartbeat(const CanFrame& f, Heartbeat& out) {
  const CobInfo info = classify(f.id);
  if (info.kind != CobKind::kHeartbeat) return DecodeStatus::kWrongId;
  if (f.rtr) return DecodeStatus::kRtr;  // node guarding (RTR) is not used on this bus
  if (f.len != 1) return DecodeStatus::kWrongLen;
  const std::uint8_t s = f.data[0];
  if (s != 0x00 && s != 0x04 && s != 0x05 && s != 0x7F) return DecodeStatus::kOutOfRange;
  out.node = info.node;
  out.state = static_cast<NmtState>(s);
  return DecodeStatus::kOk;
}

/// Slave-side NMT state machine (CiA 301 Fig. 48): returns the state after a command.
NmtState apply_nmt(NmtState s, NmtCommand c);

// ---------------------------------------------------------------- SYNC (CiA 301 7.2.5)
struct Sync {
  std::uint8_t counter = 0;  ///< 1..kSyncCounterOverflow; 0 only in a counter-less SYNC
  friend bool operator==(const Sync&, const Sync&) = default;
};
/// COB-ID 0x080, DLC 1: [counter]. counter == 0 encodes the counter-less form (DLC 0).
CanFrame encode_sync(const Sync& s);
/// The same frame written into f in place (set_classical, can.hpp).
void encode_sync_into(CanFrame& f, const Sync& s);
/// Accepts DLC 0 (counter 0) and DLC 1 with counter 1..kSyncCounterOverflow.
DecodeStatus decode_sync(const CanFrame& f, Sync& out);
/// Next counter value: 1, 2, ..., overflow, 1, ... (CiA 301 0x1019).
constexpr std::uint8_t next_sync_counter(std::uint8_t c, std::uint8_t overflow = kSyncCounterOverflow) {
  return (c >= overflow || c == 0) ? std::uint8_t{1} : static_cast<std::uint8_t>(c + 1);
}

/// SYNC producer: one SYNC per kCyclePeriod_us on the injected time; never sleeps.
struct SyncProducer {
  std::uint64_t period_ns = kCyclePeriod_ns;
  std::uint64_t next_ns = 0;
  std::uint8_t counter = 0;
  bool started = false;
  /// Returns a SYNC frame if one is due at now_ns. The schedule advances by whole
  /// periods (no drift); missed periods are skipped, not bursted.
  std::optional<CanFrame> poll(std::uint64_t now_ns);
  /// The same, writing the SYNC into out (encode_sync_into); true if one was due.
  bool poll_into(std::uint64_t now_ns, CanFrame& out);
  /// The schedule part of poll(): true if a SYNC is due at now_ns, then `counter` is its
  /// counter (never 0: DLC 1). Inline: the master's SYNC frame is built once and only its
  /// counter byte is written per cycle (Master::send_sync).
  bool advance(std::uint64_t now_ns) {
    if (!started) {
      started = true;
      next_ns = now_ns;
    }
    if (now_ns < next_ns) return false;
    // Whole periods missed; on time (the usual case) without the 64-bit division, a
    // library call on a Cortex-M (docs/cross.md).
    const std::uint64_t late_ns = now_ns - next_ns;
    next_ns += late_ns < period_ns ? period_ns : (late_ns / period_ns + 1) * period_ns;
    counter = next_sync_counter(counter);
    return true;
  }
};

// ---------------------------------------------------------------- EMCY (CiA 301 7.2.7)
/// Error codes used on this bus (CiA 301 Table 21, CiA 402 Annex).
namespace emcy_code {
inline constexpr std::uint16_t kNoError = 0x0000;  ///< error reset / no error
inline constexpr std::uint16_t kGeneric = 0x1000;
inline constexpr std::uint16_t kOverCurrent = 0x2310;  ///< continuous over current
inline constexpr std::uint16_t kTemperature = 0x4210;  ///< excess device temperature
inline constexpr std::uint16_t kSensor = 0x7300;
inline constexpr std::uint16_t kCanOverrun = 0x8110;  ///< CAN overrun (objects lost)
inline constexpr std::uint16_t kCanErrorPassive = 0x8120;
inline constexpr std::uint16_t kHeartbeatError = 0x8130;  ///< life guard / heartbeat
inline constexpr std::uint16_t kBusOffRecovered = 0x8140;
inline constexpr std::uint16_t kPdoLength = 0x8210;          ///< PDO not processed, length error
inline constexpr std::uint16_t kPdoLengthExceeded = 0x8220;  ///< PDO longer than mapped
inline constexpr std::uint16_t kSyncLength = 0x8240;         ///< unexpected SYNC data length
inline constexpr std::uint16_t kRpdoTimeout = 0x8250;
}  // namespace emcy_code

struct Emcy {
  NodeId node = 0;
  std::uint16_t error_code = 0;     ///< CiA 301 Table 21
  std::uint8_t error_register = 0;  ///< 0x1001
  std::array<std::uint8_t, 5> manufacturer{};
  friend bool operator==(const Emcy&, const Emcy&) = default;
};
/// COB-ID 0x080 + node, DLC 8: [code lo, code hi, 0x1001, 5 manufacturer bytes].
CanFrame encode_emcy(const Emcy& e);
/// Inline, as decode_heartbeat (the master's receive path).
constexpr DecodeStatus decode_emcy(const CanFrame& f, Emcy& out) {
  const CobInfo info = classify(f.id);
  if (info.kind != CobKind::kEmcy) return DecodeStatus::kWrongId;
  if (f.rtr) return DecodeStatus::kRtr;
  if (f.len != 8) return DecodeStatus::kWrongLen;
  out.node = info.node;
  out.error_code = le::get_u16(f.data.data());
  out.error_register = f.data[2];
  for (std::size_t i = 0; i < 5; ++i) out.manufacturer[i] = f.data[3 + i];
  return DecodeStatus::kOk;
}

}  // namespace flexarm::hal::canopen
