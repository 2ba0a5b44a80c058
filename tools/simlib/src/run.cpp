// The closed-loop run loop (see run.hpp).
#include "flexarm/sim/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/params_convert.hpp"
#include "flexarm/fw/run_end.hpp"
#include "flexarm/fw/scalar.hpp"
#include "flexarm/hal/units.hpp"
#include "flexarm/sim/fold_planner.hpp"
#include "flexarm/sim/metrics.hpp"
#include "flexarm/sim/scalar_convert.hpp"

namespace flexarm::sim {
namespace {

/// The plant's (double) state as the controller's measurement in its scalar S.
template <class S> fw::Measurement<S> measure(const PlantState& ps) {
  fw::Measurement<double> m{};
  for (int i = 0; i < 3; ++i) {
    m.q_rad[i] = ps.q_rad[static_cast<std::size_t>(i)];
    m.qd_rad_s[i] = ps.qd_rad_s[static_cast<std::size_t>(i)];
  }
  m.base_deflection_m = ps.base_x_m;
  m.base_velocity_m_s = ps.base_v_m_s;
  m.base_accel_m_s2 = ps.base_a_m_s2;  // the plant's true value (no estimator yet)
  return measurement_from_double<S>(m);
}

/// SensorNoise: Gaussian noise of noise_lsb LSBs, then the CAN quantisation, on q, qdot and
/// x_b. Deterministic: mt19937_64 (fully specified) and our own Box-Muller.
class SensorStage {
 public:
  explicit SensorStage(const SensorNoise& c) : c_(c), eng_(c.seed) {}
  PlantState operator()(PlantState ps) {
    if (!c_.enabled) return ps;
    for (std::size_t i = 0; i < 3; ++i) {
      ps.q_rad[i] = sense(ps.q_rad[i], hal::units::kRadPerCount);
      ps.qd_rad_s[i] = sense(ps.qd_rad_s[i], hal::units::kRadPerSecPerLsb);
    }
    ps.base_x_m = sense(ps.base_x_m, hal::units::kDeflectionMPerLsb);
    return ps;
  }

 private:
  double sense(double v, double lsb) { return std::nearbyint((v + c_.noise_lsb * lsb * normal()) / lsb) * lsb; }
  double normal() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    // (0, 1]: 53 random bits, never 0, so the log is finite.
    const double u1 = (static_cast<double>(eng_() >> 11U) + 1.0) * 0x1.0p-53;
    const double u2 = static_cast<double>(eng_() >> 11U) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * hal::units::kPi * u2);
    have_spare_ = true;
    return r * std::cos(2.0 * hal::units::kPi * u2);
  }
  SensorNoise c_;
  std::mt19937_64 eng_;
  double spare_ = 0.0;
  bool have_spare_ = false;
};

RunResult canopen_not_here() {
  RunResult r;
  r.error = "transport canopen runs the CANopen controller loop: use run_canopen() (flexarm_sim_canopen)";
  return r;
}

/// The loop with the controller in scalar S: parameters converted member-wise
/// (fw::convert_params), the plant state in and the torques out through fw::from_double /
/// fw::to_double; plant, transport and recorder in double.
template <class S> RunResult run_loop(const SimConfig& cfg, Plant& plant) {
  const auto wall0 = std::chrono::steady_clock::now();
  RunRecorder rec(cfg, plant.name(), std::string(transport_name(cfg.transport.kind)));

  const double dt = cfg.control_period_s;
  Joint3 q0{};
  for (std::size_t i = 0; i < 3; ++i) q0[i] = cfg.scenario.q0_rad[static_cast<int>(i)];
  plant.reset(q0, 0.0, 0.0);
  SensorStage sensor(cfg.sensor);
  PlantState ps = plant.state();   // the true state: recorded (metrics)
  PlantState sensed = sensor(ps);  // what the controller measures (= ps without SensorNoise)
  const fw::ArmParams<S> arm = fw::convert_params<S>(cfg.arm);
  const fw::ControlParams<S> cp = fw::convert_params<S>(cfg.control);
  const fw::ScenarioParams<S> sc = fw::convert_params<S>(cfg.scenario);
  fw::ControllerState<S> st = fw::control_init(arm, sc, measure<S>(sensed));
  rec.begin(st);
  Transport transport(cfg.transport);

  // A re-plan can move the end of motion; the hold counts from the latest end. The cap
  // only guards against an ever-moving end.
  const double t_cap = cfg.scenario.duration_s + cfg.hold_s + 1000.0;

  for (std::int64_t k = 0;; ++k) {
    const double t = static_cast<double>(k) * dt;
    if (fw::hold_is_over(t, cfg.scenario.duration_s, st.plan, cfg.hold_s, dt) || t > t_cap) break;

    const fw::Measurement<S> meas = measure<S>(ps);
    const fw::ControlOutput<S> out = fw::control_step(arm, cp, st, cfg.sensor.enabled ? measure<S>(sensed) : meas,
                                                      fw::from_double<fw::Time_s<S>>(t));
    const bool faulted = out.mode == fw::Mode::kFault;
    Joint3 tau{};
    for (std::size_t i = 0; i < 3; ++i) tau[i] = fw::to_double(out.tau_Nm[static_cast<int>(i)]);
    // The fault cycle's torque never reaches the plant (nothing applied, recorded as 0).
    const Joint3 applied = faulted ? Joint3{} : transport.apply(tau);
    rec.record(t, meas, out, st, applied);
    if (faulted) {
      rec.set_fault(fw::fault_message(out.fault), t);
      break;
    }
    const std::string perr = plant.step(applied, dt);
    if (!perr.empty()) {
      rec.set_fault(perr, t);
      break;
    }
    ps = plant.state();
    sensed = sensor(ps);
  }
  return rec.finish(st, std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
}

}  // namespace

RunResult run_scenario(const SimConfig& cfg_in, Plant& plant) {
  if (cfg_in.transport.kind == TransportKind::kCanopen) return canopen_not_here();
  // scenario.fold_planner: plan on the controller's own model first (fold_planner.hpp).
  const SimConfig cfg = with_fold_plan(cfg_in);
  switch (cfg.scalar) {
    case ScalarKind::kFloat: return run_loop<float>(cfg, plant);
    case ScalarKind::kFixed: return run_loop<fw::FixedPoint>(cfg, plant);
    case ScalarKind::kDouble: break;
  }
  return run_loop<double>(cfg, plant);
}

RunResult run_scenario(const SimConfig& cfg) {
  if (cfg.transport.kind == TransportKind::kCanopen) return canopen_not_here();
  std::string err;
  std::unique_ptr<Plant> plant = make_plant(cfg, err);
  if (!plant) {
    RunResult r;
    r.error = err.empty() ? "plant could not be created" : err;
    return r;
  }
  return run_scenario(cfg, *plant);
}

}  // namespace flexarm::sim
