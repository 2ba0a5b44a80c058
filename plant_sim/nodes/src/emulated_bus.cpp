#include "flexarm/plant/nodes/emulated_bus.hpp"

#include <cerrno>
#include <cinttypes>
#include <cmath>
#include <cstring>

#include "flexarm/hal/units_si.hpp"
#include "flexarm/sim/output_file.hpp"

namespace flexarm::plant::nodes {

namespace co = hal::canopen;

EmulatedBus::CreateResult EmulatedBus::create(hal::CanPort& port, const BusConfig& config) {
  CreateResult r;
  if (config.period_ns == 0) {
    r.error = "period must be positive";
    return r;
  }
  if (config.sensors.delay_periods > SensorConfig::kMaxDelayPeriods) {
    r.error = "sensor delay must be at most " + std::to_string(SensorConfig::kMaxDelayPeriods) + " periods";
    return r;
  }
  const auto& s = config.sensors;
  if (!(s.position_noise_rad >= 0.0 && s.velocity_noise_rad_s >= 0.0 && s.torque_noise_Nm >= 0.0 &&
        s.deflection_noise_m >= 0.0 && s.gauge_resolution_m >= 0.0 && std::isfinite(s.position_noise_rad) &&
        std::isfinite(s.velocity_noise_rad_s) && std::isfinite(s.torque_noise_Nm) &&
        std::isfinite(s.deflection_noise_m) && std::isfinite(s.gauge_resolution_m))) {
    r.error = "sensor noise and resolution must be finite and >= 0";
    return r;
  }
  if (s.encoder_counts_per_rev == 0) {
    r.error = "encoder resolution must be at least 1 count/rev";
    return r;
  }
  auto loaded = MujocoPlant::load(config.model_path);
  if (!loaded) {
    r.error = loaded.error;
    return r;
  }
  const double T = static_cast<double>(config.period_ns) * 1e-9;
  const double ratio = T / loaded.plant->timestep_s();
  if (std::fabs(ratio - std::round(ratio)) > 1e-9 * ratio || ratio < 0.5) {
    r.error = "period is not a multiple of the model timestep";
    return r;
  }
  std::unique_ptr<EmulatedBus> bus(new EmulatedBus(port, config, std::move(loaded.plant)));
  if (!config.truth_csv.empty()) {
    bus->truth_file_ = std::make_unique<sim::OutputFile>();
    if (const std::string e = bus->truth_file_->open(config.truth_csv); !e.empty()) {
      r.error = "truth log: " + e;
      return r;
    }
    bus->truth_ = bus->truth_file_->file();
    std::fputs(
        "k,t_s,base_x_m,base_v_m_s,base_a_m_s2,q1_rad,q2_rad,q3_rad,qd1_rad_s,"
        "qd2_rad_s,qd3_rad_s,tau1_Nm,tau2_Nm,tau3_Nm\n",
        bus->truth_);
  }
  r.bus = std::move(bus);
  return r;
}

EmulatedBus::EmulatedBus(hal::CanPort& port, const BusConfig& config, std::unique_ptr<MujocoPlant> plant)
    : cfg_(config),
      batch_(port),
      plant_(std::move(plant)),
      d1_(batch_, co::kDriveNodeIds[0], config.node),
      d2_(batch_, co::kDriveNodeIds[1], config.node),
      d3_(batch_, co::kDriveNodeIds[2], config.node),
      gauge_(batch_, co::kGaugeNodeId),
      drives_{&d1_, &d2_, &d3_},
      rng_(config.sensors.seed) {
  plant_->reset(cfg_.q0_rad, cfg_.base_x0_m);
  sample_into(last_);
}

EmulatedBus::~EmulatedBus() { (void)close_truth(); }

std::string EmulatedBus::close_truth() {
  if (truth_file_ == nullptr || !truth_file_->is_open()) return truth_error_;
  truth_ = nullptr;
  if (truth_error_.empty()) {
    truth_error_ = truth_file_->commit();
  } else {
    truth_file_.reset();  // removes the incomplete log
  }
  return truth_error_;
}

BusStats EmulatedBus::stats() const {
  BusStats s = stats_;
  s.tx_frames = batch_.sent();
  s.tx_dropped = batch_.dropped();
  s.emcy_sent = d1_.core().counters().emcy_sent + d2_.core().counters().emcy_sent + d3_.core().counters().emcy_sent +
                gauge_.core().counters().emcy_sent;
  return s;
}

void EmulatedBus::sample_into(TruthSample& s) const {
  s.t_s = plant_->time_s();
  s.state = plant_->state();
  s.base_a_m_s2 = plant_->base_a_m_s2();
  for (std::size_t i = 0; i < 3; ++i) s.tau_Nm[i] = drives_[i]->applied_torque_Nm();
}

void EmulatedBus::write_truth(const TruthSample& s) {
  if (truth_ == nullptr) return;
  const auto& x = s.state;
  const int n =
      std::fprintf(truth_,
                   "%" PRIu64
                   ",%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
                   "%.17g,%.17g,%.17g\n",
                   s.index, s.t_s, x.base_x_m, x.base_v_m_s, s.base_a_m_s2, x.q_rad[0], x.q_rad[1], x.q_rad[2],
                   x.qd_rad_s[0], x.qd_rad_s[1], x.qd_rad_s[2], s.tau_Nm[0], s.tau_Nm[1], s.tau_Nm[2]);
  if (n < 0 && truth_error_.empty()) {
    truth_error_ = "cannot write truth log '" + cfg_.truth_csv + "': " + std::strerror(errno);
  }
  ++truth_rows_;
}

void EmulatedBus::step_physics() {
  const Joint3 tau{d1_.applied_torque_Nm(), d2_.applied_torque_Nm(), d3_.applied_torque_Nm()};
  stepped_tau_Nm_ = tau;
  const Status st = plant_->step(tau, static_cast<double>(cfg_.period_ns) * 1e-9);
  ++stats_.steps;
  if (!st) {
    // MuJoCo diverged: restart the arm at q0 and fault the drives (EMCY 0x1000).
    ++stats_.step_failures;
    plant_->reset(cfg_.q0_rad, cfg_.base_x0_m);
    const auto now = cfg_.mode == StepMode::kLockStep ? node_ns_ : rt_next_ns_;
    for (auto* d : drives_) d->inject_fault(co::emcy_code::kGeneric, now);
  }
}

void EmulatedBus::handle_sync(const hal::RxFrame& rx, std::uint64_t now_ns) {
  co::Sync sync{};
  if (co::decode_sync(rx.frame, sync) != co::DecodeStatus::kOk) {
    // Wrong DLC, counter or an RTR: no time step, EMCY 0x8240 from every node.
    ++stats_.bad_syncs;
    for (auto* d : drives_) d->on_bad_sync();
    gauge_.on_bad_sync();
    return;
  }
  ++stats_.syncs;
  if (cfg_.mode == StepMode::kRealTime) {
    if (!rt_started_) {
      rt_started_ = true;
      rt_next_ns_ = now_ns + cfg_.period_ns;
    }
  }
  // 1. sample, with the torque applied over the period that ends here: the last physics
  // step's (0x6077), not the drives' torque now, which a controlword since then may
  // already have changed (a final disable voltage).
  TruthSample now_sample{};
  now_sample.index = cfg_.mode == StepMode::kLockStep ? stats_.syncs - 1 : stats_.steps;
  sample_into(now_sample);
  now_sample.tau_Nm = stepped_tau_Nm_;
  history_[history_n_ % history_.size()] = now_sample;
  ++history_n_;
  const std::uint64_t d = cfg_.sensors.delay_periods;
  const std::uint64_t back = d < history_n_ ? d : history_n_ - 1;
  const TruthSample& m = history_[(history_n_ - 1 - back) % history_.size()];
  // 2. TPDOs (drives 1-3, then the gauge; noise drawn in this fixed order)
  const auto& sc = cfg_.sensors;
  for (std::size_t i = 0; i < 3; ++i) {
    const auto fb = encode_feedback(sc, rng_, m.state.q_rad[i], m.state.qd_rad_s[i],
                                    hal::units::torque_to_permille(m.tau_Nm[i]).raw);
    drives_[i]->on_sync(fb, rx.t_ns, sync.counter, now_ns);  // 3. activates the latch
  }
  gauge_.on_sync(encode_deflection(sc, rng_, m.state.base_x_m), now_ns);
  // 4. truth row: state at t_k, torques applied from t_k
  for (std::size_t i = 0; i < 3; ++i) now_sample.tau_Nm[i] = drives_[i]->applied_torque_Nm();
  last_ = now_sample;
  if (cfg_.mode == StepMode::kLockStep) {
    write_truth(now_sample);
    step_physics();  // 5.
  }
}

std::uint64_t EmulatedBus::node_now(std::uint64_t now_ns) {
  if (!lockstep_time()) return now_ns;
  if (master_heard_ && now_ns > master_wall_ns_ + cfg_.master_silence_ns) {
    const std::uint64_t t = master_node_ns_ + (now_ns - master_wall_ns_ - cfg_.master_silence_ns);
    if (t > node_ns_) node_ns_ = t;
  }
  return node_ns_;
}

void EmulatedBus::note_master_frame(std::uint32_t id, std::uint64_t now_ns) {
  const co::CobInfo info = co::classify(id);
  switch (info.kind) {
    case co::CobKind::kNmt:
    case co::CobKind::kSync:
    case co::CobKind::kRpdo1:
    case co::CobKind::kRpdo2:
    case co::CobKind::kRpdo3:
    case co::CobKind::kRpdo4:
    case co::CobKind::kSdoRx: break;
    case co::CobKind::kHeartbeat:
      if (info.node == co::kMasterNodeId) break;
      return;
    default: return;
  }
  (void)node_now(now_ns);  // a silence that just ended still counts up to here
  master_heard_ = true;
  master_wall_ns_ = now_ns;
  master_node_ns_ = node_ns_;
}

void EmulatedBus::on_frames(std::span<const hal::RxFrame> rx, std::uint64_t now_ns) {
  const bool lockstep = lockstep_time();
  for (const auto& f : rx) {
    ++stats_.rx_frames;
    if (cfg_.mode == StepMode::kRealTime) poll(now_ns);  // physics up to now first
    const bool sync = co::classify(f.frame.id).kind == co::CobKind::kSync;
    hal::RxFrame g = f;
    if (lockstep) {
      note_master_frame(f.frame.id, now_ns);
      if (sync) {
        // Everything the nodes send for this SYNC goes out before its TPDO1s: what the
        // frames before it caused (TPDO2 on a statusword change), then what is due at the
        // new node time (heartbeats, deadlines). The TPDO1s are then the last frames of
        // the answer: a controller that has all four has all of it, whatever the timing.
        poll_nodes(node_ns_);
        node_ns_ += cfg_.period_ns;
        poll_nodes(node_ns_);
      }
      g.t_ns = node_ns_;  // every node timer on one time base
    }
    const std::uint64_t t = lockstep ? node_ns_ : now_ns;
    if (sync) {
      handle_sync(g, t);
      continue;
    }
    for (auto* d : drives_) d->on_frame(g, t);
    gauge_.on_frame(g, t);
  }
  flush_tx();
}

void EmulatedBus::poll_nodes(std::uint64_t node_ns) {
  for (auto* d : drives_) d->poll(node_ns);
  gauge_.poll(node_ns);
}

void EmulatedBus::poll(std::uint64_t now_ns) {
  poll_nodes(node_now(now_ns));
  if (cfg_.mode == StepMode::kRealTime && rt_started_) {
    std::size_t n = 0;
    while (now_ns >= rt_next_ns_) {
      if (n == kMaxCatchUpSteps) {
        const std::uint64_t behind = (now_ns - rt_next_ns_) / cfg_.period_ns + 1;
        stats_.skipped_steps += behind;
        rt_next_ns_ += behind * cfg_.period_ns;
        break;
      }
      TruthSample s{};
      s.index = stats_.steps;
      sample_into(s);
      write_truth(s);
      step_physics();
      rt_next_ns_ += cfg_.period_ns;
      ++n;
    }
  }
  flush_tx();
}

std::size_t EmulatedBus::service(std::uint64_t now_ns) {
  std::array<hal::RxFrame, kRxBatch> buf{};
  std::size_t total = 0;
  for (;;) {
    const std::size_t n = batch_.port().receive(buf);
    if (n == 0) break;
    total += n;
    on_frames(std::span<const hal::RxFrame>(buf.data(), n), now_ns);
    if (n < buf.size()) break;
  }
  // Frames lost in the receive queue (a SYNC, an RPDO: lock-step would silently diverge):
  // every drive reports CAN overrun.
  const std::uint64_t lost = batch_.port().counters().rx_overflow;
  if (lost != overflow_seen_) {
    stats_.rx_overflow += lost - overflow_seen_;
    overflow_seen_ = lost;
    const std::uint64_t t = node_now(now_ns);
    for (auto* d : drives_) d->on_rx_overflow(t);
  }
  poll(now_ns);
  return total;
}

void EmulatedBus::flush_tx() { batch_.flush(); }

}  // namespace flexarm::plant::nodes
