// Start-up as real drives need it (docs/hil.md "Start-up"), heap-free, on injected time:
//   0. (reset_communication) NMT reset communication to all nodes: every node answers
//      with its boot-up message, so the sequence does not depend on whether the nodes
//      booted before or after the master (CiA 302-style master boot);
//   1. wait for boot-up (0x700+N, 0x00) or a heartbeat of every node of the node table
//      (hal::canopen::kNodes; after a reset:
//      a boot-up sent after it);
//   2. configure each drive by SDO expedited writes, reading each value back:
//        0x6060 = 10 (CST), 0x6072 max torque, 0x1016:01 heartbeat consumer of the master,
//        0x1400:05 RPDO1 deadline, 0x6007 = 3 (quick stop on connection loss);
//      the gauge: 0x1017 producer heartbeat time;
//   3. NMT start (all nodes).
// A node id that boots twice during start-up (after the reset: more than one boot-up;
// without it: a boot-up once the node was seen) fails the start-up at once naming the
// node (StepError::kBootUpAgain): two nodes with one id (a second plant on the bus, one
// that booted only after the reset and so answers as an unconfigured node), or a node
// that reset and lost its configuration. Later boot-ups are the cycle's (cycle.hpp:
// kNodeNotOperational).
// CiA 402 enabling, the run, stop and disable follow in the cycle (cycle.hpp), which needs
// SYNC running. A failing step names the node and the step (StartupError; no strings).
// The sequencer never sleeps: poll(now) advances it, the platform decides how to wait.
#pragma once

#include <array>
#include <cstdint>

#include "flexarm/fw/params.hpp"
#include "flexarm/hal/canopen_master.hpp"
#include "flexarm/hal/cia402.hpp"
#include "flexarm/hal/od_index.hpp"
#include "flexarm/hal/units.hpp"

namespace flexarm::fw {

/// Every step of the controller's life that can fail, in order (start-up and cycle).
enum class Step : std::uint8_t {
  kNone = 0,
  kWaitBoot,                ///< boot-up / heartbeat of the node not seen
  kWriteMode,               ///< 0x6060 = 10
  kWriteMaxTorque,          ///< 0x6072
  kWriteHeartbeatConsumer,  ///< 0x1016:01
  kWriteRpdoDeadline,       ///< 0x1400:05
  kWriteAbortOption,        ///< 0x6007 = 3
  kWriteProducerHeartbeat,  ///< 0x1017 (gauge)
  kReadBack,                ///< value read back differs from the written one
  kNmtStart,                ///< NMT start could not be sent
};

constexpr const char* step_name(Step s) {
  switch (s) {
    case Step::kNone: return "none";
    case Step::kWaitBoot: return "wait for boot-up/heartbeat";
    case Step::kWriteMode: return "SDO write 0x6060:00 modes of operation = 10 (CST)";
    case Step::kWriteMaxTorque: return "SDO write 0x6072:00 max torque";
    case Step::kWriteHeartbeatConsumer: return "SDO write 0x1016:01 heartbeat consumer (master)";
    case Step::kWriteRpdoDeadline: return "SDO write 0x1400:05 RPDO1 deadline";
    case Step::kWriteAbortOption: return "SDO write 0x6007:00 abort connection option = 3";
    case Step::kWriteProducerHeartbeat: return "SDO write 0x1017:00 producer heartbeat";
    case Step::kReadBack: return "SDO read-back mismatch";
    case Step::kNmtStart: return "NMT start";
  }
  return "unknown";
}

/// Why a step failed.
enum class StepError : std::uint8_t {
  kNone = 0,
  kTimeout,      ///< nothing within the step's timeout
  kSdoAbort,     ///< the node answered with an SDO abort (abort_code)
  kSdoTimeout,   ///< no SDO answer within the client timeout (abort 0x05040000 sent)
  kMismatch,     ///< read-back value != written value
  kSendFailed,   ///< the port refused the frame
  kBootUpAgain,  ///< a second boot-up of the node during start-up (node id twice / reset)
};

constexpr const char* step_error_name(StepError e) {
  switch (e) {
    case StepError::kNone: return "ok";
    case StepError::kTimeout: return "timed out";
    case StepError::kSdoAbort: return "refused (SDO abort)";
    case StepError::kSdoTimeout: return "no SDO answer (timeout)";
    case StepError::kMismatch: return "read-back value differs";
    case StepError::kSendFailed: return "frame not sent";
    case StepError::kBootUpAgain: return "boot-up again during start-up (node id used twice, or the node reset)";
  }
  return "unknown";
}

struct StartupError {
  Step step = Step::kNone;
  StepError error = StepError::kNone;
  std::uint8_t node = 0;
  std::uint16_t index = 0;  ///< object of an SDO step
  std::uint8_t sub = 0;
  std::uint32_t abort_code = 0;
  std::uint32_t value = 0;     ///< written value
  std::uint32_t readback = 0;  ///< value read back (kMismatch)
  std::uint64_t t_ns = 0;      ///< when it was detected
};

/// 0x6072 max torque for a torque limit in Nm: per mille of the 0x6076 rated torque
/// (hal/units.hpp), rounded to nearest, saturated to the object's range 0..32767.
constexpr std::uint16_t max_torque_permille_for(double limit_Nm) {
  const double p = limit_Nm / hal::units::kTorqueNmPerLsb;
  if (!(p > 0.0)) return 0;
  if (p >= static_cast<double>(hal::units::kInt16Max)) return static_cast<std::uint16_t>(hal::units::kInt16Max);
  const auto whole = static_cast<std::uint16_t>(p);  // p in (0, 32767): truncation
  return static_cast<std::uint16_t>(p - whole >= 0.5 ? whole + 1 : whole);
}
/// The default 0x6072 (a constant: no floating point at run time on a board).
inline constexpr std::uint16_t kMaxTorquePermille = max_torque_permille_for(kTorqueLimit_Nm);

struct StartupParams {
  std::uint64_t boot_timeout_ns = 5'000'000'000;  ///< all nodes seen within this
  /// 0x6072, per mille of 0x6076: the torque limit (kTorqueLimit_Nm, 30000 = 0.3 Nm); a
  /// platform sets it from ControlParams::torque_limit_Nm (max_torque_permille_for).
  std::uint16_t max_torque_permille = kMaxTorquePermille;
  std::uint16_t heartbeat_consumer_ms = hal::canopen::kHeartbeatConsumer_ms;  ///< 0x1016
  std::uint16_t rpdo_deadline_ms = hal::canopen::kRpdoDeadline_ms;            ///< 0x1400:05
  std::int16_t abort_connection_option = 3;                                   ///< 0x6007: quick stop
  std::uint16_t producer_heartbeat_ms = hal::canopen::kHeartbeatProducer_ms;  ///< 0x1017
  bool reset_communication = false;                                           ///< step 0: NMT reset communication first
};

/// One SDO configuration item.
struct ConfigItem {
  Step step;
  std::uint16_t index;
  std::uint8_t sub;
  std::uint8_t size;
  std::uint32_t value;  ///< raw little-endian bits (sign-extended types masked to size)
};

class Startup {
 public:
  enum class Status : std::uint8_t { kBusy, kDone, kFailed };
  static constexpr std::size_t kNodes = hal::canopen::kNodeCount;  ///< the node table's, in its order
  static constexpr std::size_t kDriveItems = 5;

  Startup(hal::canopen::Master& master, const StartupParams& p)
      : m_(master),
        p_(p),
        drive_items_{{
            {Step::kWriteMode, hal::obj::kModesOfOperation, 0, 1,
             static_cast<std::uint32_t>(hal::cia402::kModeCyclicSyncTorque)},
            {Step::kWriteMaxTorque, hal::obj::kMaxTorque, 0, 2, p.max_torque_permille},
            {Step::kWriteHeartbeatConsumer, hal::obj::kConsumerHeartbeat, 1, 4,
             (static_cast<std::uint32_t>(hal::canopen::kMasterNodeId) << 16) | p.heartbeat_consumer_ms},
            {Step::kWriteRpdoDeadline, hal::obj::rpdo_comm(1), hal::obj::kPdoEventTimerSub, 2, p.rpdo_deadline_ms},
            {Step::kWriteAbortOption, hal::obj::kAbortConnectionOption, 0, 2,
             static_cast<std::uint32_t>(static_cast<std::uint16_t>(p.abort_connection_option))},
        }},
        gauge_item_{Step::kWriteProducerHeartbeat, hal::obj::kProducerHeartbeat, 0, 2, p.producer_heartbeat_ms} {}

  /// Advances the sequence at now_ns (call after master.receive()). Iterative: each
  /// pass of the loop either waits (returns) or moves to the next step at once.
  Status poll(std::uint64_t now_ns) {
    if (!started_) {
      started_ = true;
      t0_ns_ = now_ns;
      if (p_.reset_communication) {
        for (std::size_t i = 0; i < kNodes; ++i) boot_ups0_[i] = heartbeat(i).boot_ups;
        if (!m_.nmt(hal::canopen::NmtCommand::kResetCommunication, 0)) {
          return fail({Step::kWaitBoot, StepError::kSendFailed, 0, 0, 0, 0, 0, 0, now_ns});
        }
        return status_;
      }
    }
    if (const std::uint8_t twice = status_ == Status::kBusy ? booted_again() : 0; twice != 0) {
      return fail({Step::kWaitBoot, StepError::kBootUpAgain, twice, 0, 0, 0, 0, 0, now_ns});
    }
    while (status_ == Status::kBusy) {
      switch (phase_) {
        case Phase::kWaitBoot: {
          std::uint8_t missing = 0;
          for (std::size_t i = 0; i < kNodes && missing == 0; ++i) {
            if (!seen(i)) missing = node_def(i).id;
          }
          if (missing != 0) {
            if (now_ns - t0_ns_ > p_.boot_timeout_ns) {
              fail({Step::kWaitBoot, StepError::kTimeout, missing, 0, 0, 0, 0, 0, now_ns});
            }
            return status_;
          }
          for (std::size_t i = 0; i < kNodes; ++i) boot_ups_seen_[i] = heartbeat(i).boot_ups;
          phase_ = Phase::kConfigure;
          node_ = 0;
          item_ = 0;
          reading_ = false;
          break;
        }
        case Phase::kConfigure:
          if (!configure_step(now_ns)) return status_;
          break;
        case Phase::kNmtStart:
          if (!m_.start_all()) return fail({Step::kNmtStart, StepError::kSendFailed, 0, 0, 0, 0, 0, 0, now_ns});
          status_ = Status::kDone;
          break;
      }
    }
    return status_;
  }

  [[nodiscard]] Status status() const { return status_; }
  [[nodiscard]] const StartupError& error() const { return error_; }
  [[nodiscard]] std::uint32_t sdo_transfers() const { return transfers_; }

 private:
  enum class Phase : std::uint8_t { kWaitBoot, kConfigure, kNmtStart };

  /// Node i of the table (hal::canopen::kNodes).
  [[nodiscard]] static const hal::canopen::NodeDef& node_def(std::size_t i) { return hal::canopen::kNodes[i]; }
  [[nodiscard]] static bool is_drive(std::size_t i) { return node_def(i).role == hal::canopen::NodeRole::kDrive; }
  [[nodiscard]] const hal::monitor::HeartbeatConsumer& heartbeat(std::size_t i) const {
    return is_drive(i) ? m_.drive(node_def(i).index).heartbeat() : m_.gauge().heartbeat();
  }
  [[nodiscard]] bool seen(std::size_t i) const {
    return p_.reset_communication ? heartbeat(i).boot_ups > boot_ups0_[i] : heartbeat(i).seen;
  }
  /// The first node with a boot-up too many (0: none): after the reset exactly one; without
  /// it none once the wait for the nodes is over.
  [[nodiscard]] std::uint8_t booted_again() const {
    for (std::size_t i = 0; i < kNodes; ++i) {
      const std::uint64_t n = heartbeat(i).boot_ups;
      const bool again =
          p_.reset_communication ? n > boot_ups0_[i] + 1 : phase_ != Phase::kWaitBoot && n != boot_ups_seen_[i];
      if (again) return node_def(i).id;
    }
    return 0;
  }
  /// The SDO items of a node by its role: the drive items, or the gauge's one.
  [[nodiscard]] static std::size_t items_of(std::size_t node_index) { return is_drive(node_index) ? kDriveItems : 1; }
  [[nodiscard]] const ConfigItem& item(std::size_t node_index, std::size_t k) const {
    if (is_drive(node_index)) return drive_items_[k];
    return gauge_item_;
  }
  Status fail(const StartupError& e) {
    error_ = e;
    status_ = Status::kFailed;
    return status_;
  }

  /// One step of the SDO configuration; true: go on at once (a transfer completed or
  /// the phase changed), false: wait for the next poll (or failed).
  bool configure_step(std::uint64_t now_ns) {
    if (node_ >= kNodes) {
      phase_ = Phase::kNmtStart;
      return true;
    }
    const ConfigItem& it = item(node_, item_);
    const std::uint8_t node = node_def(node_).id;
    if (!in_flight_) {
      const bool ok = reading_ ? m_.sdo_upload(node, it.index, it.sub, now_ns)
                               : m_.sdo_download(node, it.index, it.sub, it.value, it.size, now_ns);
      if (!ok) {
        fail({it.step, StepError::kSendFailed, node, it.index, it.sub, 0, it.value, 0, now_ns});
        return false;
      }
      in_flight_ = true;
      ++transfers_;
      return false;
    }
    m_.sdo_poll(now_ns);
    const auto& r = m_.sdo_result();
    using St = hal::sdo::Client::Status;
    if (r.status == St::kBusy) return false;
    in_flight_ = false;
    if (r.status == St::kAborted) {
      const bool timeout = r.abort_code == hal::sdo::abort_code::kTimeout;
      fail({reading_ ? Step::kReadBack : it.step, timeout ? StepError::kSdoTimeout : StepError::kSdoAbort, node,
            it.index, it.sub, r.abort_code, it.value, 0, now_ns});
      return false;
    }
    if (reading_) {
      const std::uint32_t mask = it.size >= 4 ? 0xFFFFFFFFu : ((1u << (8u * it.size)) - 1u);
      if ((r.data & mask) != (it.value & mask)) {
        fail({Step::kReadBack, StepError::kMismatch, node, it.index, it.sub, 0, it.value, r.data, now_ns});
        return false;
      }
      reading_ = false;
      if (++item_ >= items_of(node_)) {
        item_ = 0;
        ++node_;
      }
    } else {
      reading_ = true;
    }
    return true;
  }

  hal::canopen::Master& m_;
  StartupParams p_;
  std::array<ConfigItem, kDriveItems> drive_items_{};
  ConfigItem gauge_item_{};
  Phase phase_ = Phase::kWaitBoot;
  Status status_ = Status::kBusy;
  StartupError error_{};
  std::uint64_t t0_ns_ = 0;
  std::array<std::uint64_t, kNodes> boot_ups0_{};
  std::array<std::uint64_t, kNodes> boot_ups_seen_{};  ///< at the end of the wait for the nodes
  bool started_ = false;
  std::size_t node_ = 0;
  std::size_t item_ = 0;
  bool reading_ = false;
  bool in_flight_ = false;
  std::uint32_t transfers_ = 0;
};

}  // namespace flexarm::fw
