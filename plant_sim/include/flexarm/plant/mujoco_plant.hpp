// MuJoCo plant of the flexible-base planar 3R arm (paper Fig. 1, Table I): an
// implementation of the physics independent of the controller's hand-derived model.
// Linux host code. Errors are reported by value (Status, LoadResult::error); nothing in
// this API throws. Not thread-safe: one plant per thread.
//
// Generalized coordinates, in this order everywhere (4-vectors, 4x4 matrices):
//   (x_b, q1, q2, q3): base deflection along x [m]; q1 from +x CCW, q2, q3 relative [rad].
// See plant_sim/model/flexarm.xml and docs/plant.md.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>

#include "flexarm/hal/canopen.hpp"

namespace flexarm::plant {

using Joint3 = std::array<double, 3>;
using Vec4 = Eigen::Matrix<double, 4, 1>;
using Mat4 = Eigen::Matrix<double, 4, 4>;
using Mat23 = Eigen::Matrix<double, 2, 3>;

/// Positions and velocities of the 4 generalized coordinates.
struct State {
  double base_x_m = 0.0;
  double base_v_m_s = 0.0;
  Joint3 q_rad{};
  Joint3 qd_rad_s{};
};

/// Success, or failure with a message.
struct Status {
  bool ok = true;
  std::string message;
  explicit operator bool() const { return ok; }
  static Status success() { return {}; }
  static Status failure(std::string msg) { return {false, std::move(msg)}; }
};

/// The MJCF shipped with the library (compile-time path into the source tree).
std::string default_model_path();

class MujocoPlant {
 public:
  struct LoadResult {
    std::unique_ptr<MujocoPlant> plant;  ///< null on failure
    std::string error;                   ///< empty on success
    explicit operator bool() const { return plant != nullptr; }
  };

  /// Loads and checks an MJCF: four joints base_x (slide), q1, q2, q3 (hinge), in this
  /// order, one dof each, and a site "tip". Never crashes on a missing or invalid file:
  /// the reason is in LoadResult::error. The plant starts reset to q = 0, at rest.
  [[nodiscard]] static LoadResult load(const std::string& model_path = default_model_path());

  ~MujocoPlant();
  MujocoPlant(const MujocoPlant&) = delete;
  MujocoPlant& operator=(const MujocoPlant&) = delete;
  MujocoPlant(MujocoPlant&&) = delete;
  MujocoPlant& operator=(MujocoPlant&&) = delete;

  /// Time 0, the given configuration and velocities, zero torque.
  void reset(const Joint3& q0_rad, double base_x_m = 0.0, double base_v_m_s = 0.0, const Joint3& qd0_rad_s = {});

  /// Holds tau (joint torques on q1..q3, Nm) constant over period_s and integrates at the
  /// model timestep (period / timestep substeps; the period must be a positive integer
  /// multiple of the timestep to 1e-9 relative). Fails without stepping on a bad period or
  /// non-finite torque; fails after stepping if MuJoCo flagged a bad (non-finite) state,
  /// in which case the plant must be reset.
  [[nodiscard]] Status step(const Joint3& tau_Nm, double period_s = hal::canopen::kCyclePeriod_s);

  // Current state (after the last step or reset).
  double time_s() const;
  double base_x_m() const;
  double base_v_m_s() const;
  /// True base acceleration at the current state under the torque of the last step
  /// (mj_forward's qacc after the last substep; zero torque after reset).
  double base_a_m_s2() const;
  Joint3 q_rad() const;
  Joint3 qd_rad_s() const;
  Joint3 qdd_rad_s2() const;
  State state() const;
  /// Tip (site "tip") relative to joint 1, x and y [m], from MuJoCo's kinematics.
  std::array<double, 2> tip_position_m() const;
  double timestep_s() const;

  // Dynamics at an arbitrary state (evaluated on a scratch mjData; the simulation is
  // not disturbed). M qacc + bias = passive + applied.
  /// Full mass matrix over (x_b, q1, q2, q3) (mj_fullM).
  Mat4 mass_matrix(const State& s) const;
  /// Velocity-product forces (qfrc_bias; gravity is off).
  Vec4 bias(const State& s) const;
  /// Spring and damping forces (qfrc_passive), honouring the enable switches.
  Vec4 passive(const State& s) const;
  /// Tip relative to joint 1 at state s.
  std::array<double, 2> tip_position_m(const State& s) const;
  /// Tip Jacobian J_e = d(tip x, y)/d(q1, q2, q3) at state s (mj_jacSite).
  Mat23 tip_jacobian(const State& s) const;

  /// 1/2 v^T M(q) v.
  double kinetic_energy_J(const State& s) const;
  /// 1/2 k_b x_b^2 (0 with the stiffness disabled).
  double potential_energy_J(const State& s) const;
  double total_energy_J(const State& s) const;
  double total_energy_J() const { return total_energy_J(state()); }
  /// Total linear momentum along x: H_b v_b + h_bm qdot (row 0 of M times v).
  double momentum_x_Ns(const State& s) const;
  double momentum_x_Ns() const { return momentum_x_Ns(state()); }

  /// MuJoCo's own energy (mjData.energy, potential + kinetic) at the current state.
  double mujoco_energy_J() const;

  /// Base and joint damping on/off (on after load).
  void set_damping_enabled(bool on);
  /// Base spring on/off (on after load).
  void set_stiffness_enabled(bool on);
  bool damping_enabled() const;
  bool stiffness_enabled() const;

 private:
  struct Impl;
  explicit MujocoPlant(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace flexarm::plant
