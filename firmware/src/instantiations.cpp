// Explicit instantiations for the scalar families the firmware ships with (double, float,
// FixedPoint): compiling them
// here, with -fno-exceptions -fno-rtti and EIGEN_NO_MALLOC, checks the embedded rules
// on every build (host and Cortex-M4F).
#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/cycle.hpp"
#include "flexarm/fw/estimator.hpp"
#include "flexarm/fw/model.hpp"

namespace flexarm::fw {
template ModelTerms<double> compute_model(const ArmParams<double>&, const Vec3<double>&, const Vec3<double>&);
template ModelTerms<float> compute_model(const ArmParams<float>&, const Vec3<float>&, const Vec3<float>&);
template ControlOutput<double> control_step(const ArmParams<double>&, const ControlParams<double>&,
                                            ControllerState<double>&, const Measurement<double>&, double);
template ControlOutput<float> control_step(const ArmParams<float>&, const ControlParams<float>&,
                                           ControllerState<float>&, const Measurement<float>&, float);
using Fx = FixedPoint;
template ModelTerms<Fx> compute_model(const ArmParams<Fx>&, const Vec3<Angle_rad<Fx>>&, const Vec3<Rate_rad_s<Fx>>&);
template ControlOutput<Fx> control_step(const ArmParams<Fx>&, const ControlParams<Fx>&, ControllerState<Fx>&,
                                        const Measurement<Fx>&, Time_s<Fx>);
template ControllerState<Fx> control_init(const ArmParams<Fx>&, const ScenarioParams<Fx>&, const Measurement<Fx>&);
template ControllerState<Fx> control_init(const ScenarioParams<Fx>&, const Measurement<Fx>&,
                                          const Vec2<Position_m<Fx>>&);
template class BaseEstimator<double>;
template class JointObserver<double>;
template class BaseEstimator<float>;
template class JointObserver<float>;
template class BasicCycle<double, hal::canopen::Master>;
template class Cycle<double>;
template class BaseEstimator<FixedPoint>;
template class JointObserver<FixedPoint>;
template class BasicCycle<FixedPoint, hal::canopen::Master>;
template class Cycle<FixedPoint>;
template class BasicCycle<float, hal::canopen::Master>;
template class Cycle<float>;
}  // namespace flexarm::fw
