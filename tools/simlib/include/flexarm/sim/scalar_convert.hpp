// The controller's structs between double (plant, recorder) and the controller scalar S,
// field by field through fw::from_double / fw::to_double (firmware/include/flexarm/fw/
// scalar.hpp), so a new scalar type needs nothing here. S = double: plain copies.
#pragma once

#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/scalar.hpp"
#include "flexarm/fw/types.hpp"

namespace flexarm::sim {

template <class T> fw::Vec3<T> vec_from_double(const fw::Vec3<double>& v) {
  return fw::Vec3<T>(fw::from_double<T>(v[0]), fw::from_double<T>(v[1]), fw::from_double<T>(v[2]));
}
template <class S> fw::Vec3<double> vec_to_double(const fw::Vec3<S>& v) {
  return fw::Vec3<double>(fw::to_double(v[0]), fw::to_double(v[1]), fw::to_double(v[2]));
}
template <class S> fw::Vec2<double> vec_to_double(const fw::Vec2<S>& v) {
  return fw::Vec2<double>(fw::to_double(v[0]), fw::to_double(v[1]));
}

template <class S> fw::Measurement<S> measurement_from_double(const fw::Measurement<double>& m) {
  fw::Measurement<S> r{};
  r.q_rad = vec_from_double<typename decltype(r.q_rad)::Scalar>(m.q_rad);
  r.qd_rad_s = vec_from_double<typename decltype(r.qd_rad_s)::Scalar>(m.qd_rad_s);
  r.base_deflection_m = fw::from_double<decltype(r.base_deflection_m)>(m.base_deflection_m);
  r.base_velocity_m_s = fw::from_double<decltype(r.base_velocity_m_s)>(m.base_velocity_m_s);
  r.base_accel_m_s2 = fw::from_double<decltype(r.base_accel_m_s2)>(m.base_accel_m_s2);
  return r;
}

template <class S> fw::Measurement<double> measurement_to_double(const fw::Measurement<S>& m) {
  fw::Measurement<double> r{};
  r.q_rad = vec_to_double(m.q_rad);
  r.qd_rad_s = vec_to_double(m.qd_rad_s);
  r.base_deflection_m = fw::to_double(m.base_deflection_m);
  r.base_velocity_m_s = fw::to_double(m.base_velocity_m_s);
  r.base_accel_m_s2 = fw::to_double(m.base_accel_m_s2);
  return r;
}

template <class S> fw::ControlOutput<double> output_to_double(const fw::ControlOutput<S>& o) {
  fw::ControlOutput<double> r{};
  r.tau_Nm = vec_to_double(o.tau_Nm);
  r.mode = o.mode;
  r.fault = o.fault;
  r.flags = o.flags;
  r.det_a = fw::to_double(o.det_a);
  r.beta = fw::to_double(o.beta);
  r.com_speed_m_s = fw::to_double(o.com_speed_m_s);
  r.base_accel_used_m_s2 = fw::to_double(o.base_accel_used_m_s2);
  r.tip_m = vec_to_double(o.tip_m);
  r.tip_v_m_s = vec_to_double(o.tip_v_m_s);
  r.tip_desired_m = vec_to_double(o.tip_desired_m);
  r.s = fw::to_double(o.s);
  r.qdd_ref_rad_s2 = vec_to_double(o.qdd_ref_rad_s2);
  return r;
}

}  // namespace flexarm::sim
