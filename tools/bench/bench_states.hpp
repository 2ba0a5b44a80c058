// Inputs for the control-law benchmarks (flexarm-bench, flexarm-step-count): a state and
// a measurement that put control_step in the requested mode, robust profile, default
// scenario (momentum-conservation strategy, q0 = [0 20 20] deg).
//   outside: t = 0.12 s at q0, small joint speeds and base motion (so no term of the
//            step is trivially zero), no base acceleration -> Mode::kVibrationSuppression
//            (eq. (13) with the CoM anticipation of the robust profile).
//   inside:  the same, but one step with |a_b| above the entry threshold first -> the
//            neighbourhood is entered and, with |beta| below the exit threshold at q0,
//            never left: Mode::kNeighbourhood (eq. (18) + reparameterisation).
// At t = 0.12 s the plan has barely moved, so the torques are small and within limits.
// The same measurement is fed at the same time every step, so every step does the same
// work (the state stays in its mode; the benchmarks check it before and after).
#pragma once

#include "flexarm/fw/control_law.hpp"

namespace flexarm::bench {

enum class Region { kOutside, kInside };

template <class S> struct StepInputs {
  fw::ArmParams<S> arm{};
  fw::ControlParams<S> cp = fw::robust_profile<S>();
  fw::ControllerState<S> st{};
  fw::Measurement<S> meas{};
  fw::Time_s<S> t_s = fw::Time_s<S>(0.12);
};

/// Builds the inputs and runs one step; `mode` is the mode that step reported (the
/// caller checks it is the wanted one: kVibrationSuppression or kNeighbourhood).
template <class S> StepInputs<S> make_step_inputs(Region r, fw::Mode& mode) {
  using W = fw::Rate_rad_s<S>;
  StepInputs<S> in{};
  const fw::ScenarioParams<S> sc{};
  in.meas.q_rad = sc.q0_rad;
  in.st = fw::control_init(in.arm, sc, in.meas);
  in.meas.qd_rad_s = fw::Vec3<W>(W(0.01), W(-0.01), W(0.005));
  in.meas.base_deflection_m = fw::Deflection_m<S>(2e-5);
  in.meas.base_velocity_m_s = fw::BaseVelocity_m_s<S>(2e-4);
  if (r == Region::kInside) {
    fw::Measurement<S> kick = in.meas;
    kick.base_accel_m_s2 = fw::BaseAccel_m_s2<S>(fw::Ratio_1<S>(2) * in.cp.entry_base_accel_m_s2);
    (void)fw::control_step(in.arm, in.cp, in.st, kick, in.t_s);
  }
  mode = fw::control_step(in.arm, in.cp, in.st, in.meas, in.t_s).mode;
  return in;
}

constexpr fw::Mode wanted_mode(Region r) {
  return r == Region::kInside ? fw::Mode::kNeighbourhood : fw::Mode::kVibrationSuppression;
}

}  // namespace flexarm::bench
