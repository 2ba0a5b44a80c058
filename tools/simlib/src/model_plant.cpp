// Rigid-model plant: the firmware's own model (fw::compute_model) as a plant,
//   M(q) [a_b; qdd] + [hdot_bm qd; c_m] = [-k_b x_b - d_b v_b; tau - D_m qd],
// integrated with classic RK4 at a fixed substep. Deterministic and independent of MuJoCo.
#include <Eigen/Dense>
#include <cmath>
#include <string>

#include "flexarm/fw/model.hpp"
#include "flexarm/sim/plant.hpp"

namespace flexarm::sim {
namespace {

using V8 = Eigen::Matrix<double, 8, 1>;  // (x_b, q1..q3, v_b, qd1..qd3)

class ModelPlant final : public Plant {
 public:
  ModelPlant(const fw::ArmParams<double>& arm, double substep_s) : arm_(arm), h_(substep_s) {}

  void reset(const Joint3& q0_rad, double base_x_m, double base_v_m_s) override {
    x_.setZero();
    x_[0] = base_x_m;
    x_[4] = base_v_m_s;
    for (int i = 0; i < 3; ++i) x_[1 + i] = q0_rad[static_cast<std::size_t>(i)];
    t_ = 0.0;
    steps_ = 0;
    tau_ = {};
    acc_ = accel(x_, tau_);
  }

  std::string step(const Joint3& tau_Nm, double period_s) override {
    for (double v : tau_Nm) {
      if (!std::isfinite(v)) return "model plant: non-finite torque";
    }
    const double ratio = period_s / h_;
    const long n = std::lround(ratio);
    if (n < 1 || std::abs(ratio - static_cast<double>(n)) > 1e-9 * ratio) {
      return "model plant: period is not a positive multiple of the substep";
    }
    tau_ = tau_Nm;
    for (long k = 0; k < n; ++k) {
      const V8 k1 = deriv(x_);
      const V8 k2 = deriv(x_ + (0.5 * h_) * k1);
      const V8 k3 = deriv(x_ + (0.5 * h_) * k2);
      const V8 k4 = deriv(x_ + h_ * k3);
      x_ += (h_ / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    steps_ += n;
    t_ = static_cast<double>(steps_) * h_;
    acc_ = accel(x_, tau_);
    for (int i = 0; i < 8; ++i) {
      if (!std::isfinite(x_[i])) return "model plant: state is not finite";
    }
    return {};
  }

  PlantState state() const override {
    PlantState s{};
    s.t_s = t_;
    s.base_x_m = x_[0];
    s.base_v_m_s = x_[4];
    s.base_a_m_s2 = acc_[0];
    for (std::size_t i = 0; i < 3; ++i) {
      s.q_rad[i] = x_[static_cast<int>(1 + i)];
      s.qd_rad_s[i] = x_[static_cast<int>(5 + i)];
    }
    return s;
  }

  std::string name() const override { return "model"; }

 private:
  Eigen::Vector4d accel(const V8& x, const Joint3& tau) const {
    const fw::Vec3<double> q = x.segment<3>(1);
    const fw::Vec3<double> qd = x.segment<3>(5);
    const fw::ModelTerms<double> m = fw::compute_model(arm_, q, qd);
    const Eigen::Matrix4d M = fw::full_mass_matrix(m);
    Eigen::Vector4d rhs = -fw::full_bias(m);
    rhs[0] += -arm_.base_stiffness_N_m * x[0] - arm_.base_damping_Ns_m * x[4];
    for (int i = 0; i < 3; ++i) {
      rhs[1 + i] += tau[static_cast<std::size_t>(i)] - arm_.joint_damping_Nms_rad[static_cast<std::size_t>(i)] * qd[i];
    }
    return M.ldlt().solve(rhs);
  }

  V8 deriv(const V8& x) const {
    V8 d;
    d.head<4>() = x.tail<4>();
    d.tail<4>() = accel(x, tau_);
    return d;
  }

  fw::ArmParams<double> arm_;
  double h_;
  V8 x_ = V8::Zero();
  double t_ = 0.0;
  long steps_ = 0;
  Joint3 tau_{};
  Eigen::Vector4d acc_ = Eigen::Vector4d::Zero();
};

}  // namespace

std::unique_ptr<Plant> make_model_plant(const fw::ArmParams<double>& arm, double substep_s) {
  return std::make_unique<ModelPlant>(arm, substep_s);
}

}  // namespace flexarm::sim
