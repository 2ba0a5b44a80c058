// Member-wise conversion of the double parameter sets (what host tools configure:
// flexarm-sim, flexarm-ctl, tests) into the controller scalar S, every value through
// fw::from_double (scalar.hpp). One line per field: a new field of params.hpp gets its
// line here, converted to that field's quantity type. S = double is the identity, bit
// for bit.
#pragma once

#include <array>
#include <cstddef>

#include "flexarm/fw/params.hpp"
#include "flexarm/fw/scalar.hpp"
#include "flexarm/fw/types.hpp"

namespace flexarm::fw {

namespace convert_detail {
template <class S, std::size_t N> std::array<S, N> array(const std::array<double, N>& a) {
  std::array<S, N> r{};
  for (std::size_t i = 0; i < N; ++i) r[i] = from_double<S>(a[i]);
  return r;
}
template <class S> Vec3<S> vec3(const Vec3<double>& v) {
  return Vec3<S>(from_double<S>(v[0]), from_double<S>(v[1]), from_double<S>(v[2]));
}
}  // namespace convert_detail

template <class S> ArmParams<S> convert_params(const ArmParams<double>& p) {
  using convert_detail::array;
  ArmParams<S> r{};
  r.base_mass_kg = from_double<decltype(r.base_mass_kg)>(p.base_mass_kg);
  r.base_stiffness_N_m = from_double<decltype(r.base_stiffness_N_m)>(p.base_stiffness_N_m);
  r.base_damping_Ns_m = from_double<decltype(r.base_damping_Ns_m)>(p.base_damping_Ns_m);
  r.rod_mass_kg = array<typename decltype(r.rod_mass_kg)::value_type>(p.rod_mass_kg);
  r.distal_mass_kg = array<typename decltype(r.distal_mass_kg)::value_type>(p.distal_mass_kg);
  r.length_m = array<typename decltype(r.length_m)::value_type>(p.length_m);
  r.rod_com_m = array<typename decltype(r.rod_com_m)::value_type>(p.rod_com_m);
  r.inertia_about_joint_kgm2 =
      array<typename decltype(r.inertia_about_joint_kgm2)::value_type>(p.inertia_about_joint_kgm2);
  r.joint_damping_Nms_rad = array<typename decltype(r.joint_damping_Nms_rad)::value_type>(p.joint_damping_Nms_rad);
  return r;
}

template <class S> ControlParams<S> convert_params(const ControlParams<double>& p) {
  ControlParams<S> r{};
  r.kd_x_1_s = from_double<decltype(r.kd_x_1_s)>(p.kd_x_1_s);
  r.kd_y_1_s = from_double<decltype(r.kd_y_1_s)>(p.kd_y_1_s);
  r.kp_x_1_s2 = from_double<decltype(r.kp_x_1_s2)>(p.kp_x_1_s2);
  r.kp_y_1_s2 = from_double<decltype(r.kp_y_1_s2)>(p.kp_y_1_s2);
  r.km_1_s = from_double<decltype(r.km_1_s)>(p.km_1_s);
  r.gb_Ns_m = from_double<decltype(r.gb_Ns_m)>(p.gb_Ns_m);
  r.momentum_bleed_1_s = from_double<decltype(r.momentum_bleed_1_s)>(p.momentum_bleed_1_s);
  r.entry_base_accel_m_s2 = from_double<decltype(r.entry_base_accel_m_s2)>(p.entry_base_accel_m_s2);
  r.entry_beta_inv_kgm3 = from_double<decltype(r.entry_beta_inv_kgm3)>(p.entry_beta_inv_kgm3);
  r.exit_beta_inv_kgm3 = from_double<decltype(r.exit_beta_inv_kgm3)>(p.exit_beta_inv_kgm3);
  r.beta_max_inv_kgm3 = from_double<decltype(r.beta_max_inv_kgm3)>(p.beta_max_inv_kgm3);
  r.max_entries = from_double<decltype(r.max_entries)>(p.max_entries);
  r.entry_guard_s = from_double<decltype(r.entry_guard_s)>(p.entry_guard_s);
  r.hold_speed = p.hold_speed;
  r.hold_speed_gain = from_double<decltype(r.hold_speed_gain)>(p.hold_speed_gain);
  r.hold_ramp_s = from_double<decltype(r.hold_ramp_s)>(p.hold_ramp_s);
  r.com_anticipation_gain = from_double<decltype(r.com_anticipation_gain)>(p.com_anticipation_gain);
  r.release_ramp_s = from_double<decltype(r.release_ramp_s)>(p.release_ramp_s);
  r.anticipation_after_exit = p.anticipation_after_exit;
  r.replan_min_s = from_double<decltype(r.replan_min_s)>(p.replan_min_s);
  r.base_accel_source = p.base_accel_source;
  r.torque_limit_Nm = from_double<decltype(r.torque_limit_Nm)>(p.torque_limit_Nm);
  r.joint_speed_limit_rad_s = from_double<decltype(r.joint_speed_limit_rad_s)>(p.joint_speed_limit_rad_s);
  r.base_deflection_limit_m = from_double<decltype(r.base_deflection_limit_m)>(p.base_deflection_limit_m);
  return r;
}

template <class S> ScenarioParams<S> convert_params(const ScenarioParams<double>& p) {
  ScenarioParams<S> r{};
  r.strategy = p.strategy;
  r.q0_rad = convert_detail::vec3<Angle_rad<S>>(p.q0_rad);
  r.path_length_m = from_double<decltype(r.path_length_m)>(p.path_length_m);
  r.duration_s = from_double<decltype(r.duration_s)>(p.duration_s);
  r.fold_plan.folds = p.fold_plan.folds;
  r.fold_plan.anticipation = convert_detail::array<Ratio_1<S>>(p.fold_plan.anticipation);
  return r;
}

}  // namespace flexarm::fw
