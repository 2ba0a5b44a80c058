// Scripted fake devices behind a MemoryCanPort (test-only, may allocate): three CiA 402
// drives and the gauge. They answer SDO, follow NMT and controlwords, send TPDO1 at each
// SYNC from a given state, latch RPDO1 torques and apply them at the next SYNC.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "flexarm/hal/canopen.hpp"
#include "flexarm/hal/cia402.hpp"
#include "flexarm/hal/memory_can_port.hpp"
#include "flexarm/hal/pdo.hpp"
#include "flexarm/hal/sdo.hpp"
#include "flexarm/hal/units_si.hpp"

namespace flexarm::test {

namespace co = hal::canopen;
namespace pdo = hal::pdo;
namespace cia402 = hal::cia402;
namespace sdo = hal::sdo;

struct FakeNode {
  co::NodeId id = 0;
  co::NmtState nmt = co::NmtState::kPreOperational;
  std::map<std::pair<std::uint16_t, std::uint8_t>, std::uint32_t> od;
  std::uint16_t refuse_index = 0;  ///< SDO write to this index -> abort
  std::uint32_t refuse_code = sdo::abort_code::kInvalidValue;
  std::uint16_t corrupt_index = 0;  ///< read-back of this index returns value + 1
  bool sdo_mute = false;            ///< never answers SDO
  bool silent = false;              ///< sends nothing at all
  bool send_tpdo = true;
  bool send_heartbeat = true;
  cia402::DriveStateMachine sm{};
  std::int16_t torque_pending = 0;     ///< last RPDO1
  std::int16_t torque_applied = 0;     ///< latched at SYNC
  std::vector<std::uint64_t> rpdo1_t;  ///< reception times of RPDO1
};

class FakeBus {
 public:
  explicit FakeBus(hal::MemoryCanPort<1024>& port, const hal::ManualClock& clock) : port_(port), clock_(clock) {
    for (std::size_t i = 0; i < 4; ++i) nodes[i].id = static_cast<co::NodeId>(i + 1);
    for (std::size_t i = 0; i < 3; ++i) nodes[i].sm.on_init_complete();
  }
  std::array<FakeNode, 4> nodes{};
  // Plant state the TPDOs report.
  std::array<double, 3> q{}, qd{};
  double deflection_m = 0.0;
  std::vector<hal::CanFrame> log;  ///< every frame the master sent, in order
  std::vector<std::uint64_t> log_t;
  int syncs = 0;

  void boot_all() {
    for (auto& n : nodes) {
      if (!n.silent) send(co::encode_heartbeat({n.id, co::NmtState::kBootUp}));
    }
  }
  void heartbeat_all() {
    for (auto& n : nodes) {
      if (!n.silent && n.send_heartbeat) send(co::encode_heartbeat({n.id, n.nmt}));
      // TPDO2 event timer (100 ms): statusword refresh while operational.
      if (!n.silent && n.id <= 3 && n.nmt == co::NmtState::kOperational) status(n);
    }
  }
  void status(FakeNode& n) { send(pdo::encode(n.id, pdo::Status{n.sm.statusword()})); }

  /// Processes everything the master sent. Returns true if a SYNC was among it.
  bool process() {
    bool sync = false;
    while (auto f = port_.take_tx()) {
      log.push_back(*f);
      log_t.push_back(clock_.now_ns());
      const co::CobInfo info = co::classify(f->id);
      if (info.kind == co::CobKind::kNmt) {
        co::NmtMessage m{};
        if (co::decode_nmt(*f, m) == co::DecodeStatus::kOk) {
          for (auto& n : nodes) {
            if (m.node != 0 && m.node != n.id) continue;
            const auto before = n.nmt;
            n.nmt = co::apply_nmt(n.nmt, m.command);
            // Entering operational: event-driven TPDO2 goes out once.
            if (!n.silent && n.id <= 3 && before != n.nmt && n.nmt == co::NmtState::kOperational) status(n);
          }
        }
      } else if (info.kind == co::CobKind::kSync) {
        sync = true;
        ++syncs;
        on_sync();
      } else if (info.node >= 1 && info.node <= 4) {
        FakeNode& n = nodes[info.node - 1u];
        if (n.silent) continue;
        if (info.kind == co::CobKind::kSdoRx) on_sdo(n, *f);
        if (info.kind == co::CobKind::kRpdo1 && info.node <= 3) {
          pdo::TorqueCommand t{};
          if (pdo::decode(*f, n.id, t) == co::DecodeStatus::kOk) {
            n.torque_pending = t.target_torque_permille;
            n.rpdo1_t.push_back(clock_.now_ns());
          }
        }
        if (info.kind == co::CobKind::kRpdo2 && info.node <= 3) {
          pdo::Control c{};
          if (pdo::decode(*f, n.id, c) == co::DecodeStatus::kOk) {
            const auto before = n.sm.statusword();
            n.sm.on_controlword(c.controlword);
            if (n.sm.state == cia402::State::kQuickStopActive) n.sm.on_quick_stop_done();
            if (n.sm.statusword() != before) status(n);
          }
        }
      }
    }
    return sync;
  }
  std::array<double, 3> applied_torque_Nm() const {
    std::array<double, 3> t{};
    for (std::size_t i = 0; i < 3; ++i) t[i] = hal::units::permille_to_torque_Nm(nodes[i].torque_applied);
    return t;
  }
  void send(const hal::CanFrame& f) { port_.inject(f); }

 private:
  void on_sync() {
    for (std::size_t i = 0; i < 3; ++i) {
      FakeNode& n = nodes[i];
      n.torque_applied = n.sm.follows_target() ? n.torque_pending : std::int16_t{0};
      if (n.silent || !n.send_tpdo || n.nmt != co::NmtState::kOperational) continue;
      pdo::Feedback fb{};
      fb.position_counts = hal::units::rad_to_counts(q[i]).raw;
      fb.velocity_lsb = hal::units::rad_s_to_velocity_lsb(qd[i]).raw;
      fb.torque_permille = n.torque_applied;
      send(pdo::encode(n.id, fb));
    }
    FakeNode& g = nodes[3];
    if (!g.silent && g.send_tpdo && g.nmt == co::NmtState::kOperational) {
      send(pdo::encode(4, pdo::Deflection{hal::units::m_to_deflection_lsb(deflection_m).raw}));
    }
  }
  void on_sdo(FakeNode& n, const hal::CanFrame& f) {
    if (n.sdo_mute) return;
    sdo::Message m{};
    if (sdo::decode(f, n.id, true, m) != co::DecodeStatus::kOk) return;
    sdo::Message r{};
    r.index = m.index;
    r.sub = m.sub;
    if (m.kind == sdo::Kind::kDownloadRequest) {
      if (m.index == n.refuse_index) {
        r.kind = sdo::Kind::kAbort;
        r.data = n.refuse_code;
      } else {
        n.od[{m.index, m.sub}] = m.data;
        r.kind = sdo::Kind::kDownloadResponse;
      }
    } else if (m.kind == sdo::Kind::kUploadRequest) {
      auto it = n.od.find({m.index, m.sub});
      if (it == n.od.end()) {
        r.kind = sdo::Kind::kAbort;
        r.data = sdo::abort_code::kNoObject;
      } else {
        r.kind = sdo::Kind::kUploadResponse;
        r.size = 4;
        r.data = it->second + (m.index == n.corrupt_index ? 1u : 0u);
      }
    } else {
      return;
    }
    send(sdo::encode(n.id, false, r));
  }
  hal::MemoryCanPort<1024>& port_;
  const hal::ManualClock& clock_;
};

}  // namespace flexarm::test
