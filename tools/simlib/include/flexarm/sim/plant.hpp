// The plant as the run loop sees it: a small adapter over plant_sim's MujocoPlant (or
// the rigid-model plant), shaped like plant_sim's API: reset, step(tau, period) holding
// the torque, and the true state and base acceleration.
#pragma once

#include <memory>
#include <string>

#include "flexarm/fw/params.hpp"
#include "flexarm/sim/config.hpp"
#include "flexarm/sim/transport.hpp"

namespace flexarm::sim {

struct PlantState {
  double t_s = 0.0;
  double base_x_m = 0.0;
  double base_v_m_s = 0.0;
  double base_a_m_s2 = 0.0;  ///< true base acceleration under the last step's torque
  Joint3 q_rad{};
  Joint3 qd_rad_s{};
};

class Plant {
 public:
  virtual ~Plant() = default;
  virtual void reset(const Joint3& q0_rad, double base_x_m, double base_v_m_s) = 0;
  /// Holds tau over period_s. Returns an empty string on success, else the reason.
  virtual std::string step(const Joint3& tau_Nm, double period_s) = 0;
  virtual PlantState state() const = 0;
  virtual std::string name() const = 0;
};

/// The rigid-body model of the firmware (fw::compute_model: H_b, h_bm, H_m, c_m, base
/// spring/damper, joint damping) integrated with classic RK4 at substep_s. Not an
/// independent check of the controller's model, but always available and cheap.
std::unique_ptr<Plant> make_model_plant(const fw::ArmParams<double>& arm, double substep_s = 1e-4);

/// plant_sim's MuJoCo plant with its shipped model; null (and error set) if it is not
/// built in or fails to load.
std::unique_ptr<Plant> make_mujoco_plant(std::string& error);

/// The configured plant; null and error set on failure.
std::unique_ptr<Plant> make_plant(const SimConfig& cfg, std::string& error);

}  // namespace flexarm::sim
