// The estimator bookkeeping of the cycle: the two observers (fw/estimator.hpp) and what
// they need from one cycle to the next, i.e. the reference accelerations the drives are
// applying (the torque of cycle k-2 over the interval that just ended, cycle k-1's from
// now on) and the imposed force at the start of the interval. The cycle (cycle.hpp,
// running()) calls joints(), computes the model terms, then base(), then the law, then
// commanded().
#pragma once

#include <cstdint>

#include "flexarm/fw/control_law.hpp"
#include "flexarm/fw/estimator.hpp"
#include "flexarm/fw/model.hpp"
#include "flexarm/fw/types.hpp"

namespace flexarm::fw {

template <class S> class CycleEstimator {
 public:
  CycleEstimator(const ArmParams<S>& arm, const Estimators<S>& e)
      : bodies_(link_bodies(arm)), base_(e.base), joints_(e.joints), ok_(e.ok) {}

  /// The joint state from this cycle's feedback (arrived: bit i, joint i's TPDO1 of this
  /// SYNC is in): q and qd of the measurement. A measured speed beyond speed_limit reaches
  /// the law's check unfiltered (the observer would delay it): it is a safety check on what
  /// the drives report. m's base part is base()'s (joints() leaves it as it is).
  void joints(std::uint8_t arrived, const Vec3<Angle_rad<S>>& q_meas, const Vec3<Rate_rad_s<S>>& qd_meas,
              Rate_rad_s<S> speed_limit, Measurement<S>& m) {
    // Over the interval that just ended the drives applied the torque of cycle k-2, i.e.
    // its reference acceleration qdd_prev_.
    const JointEstimate<S> je = joints_.update(arrived, q_meas, qd_meas, qdd_prev_);
    m.q_rad = je.q_rad;
    m.qd_rad_s = je.qd_rad_s;
    for (int i = 0; i < kJoints; ++i) {
      if (speed_limit < math::abs(qd_meas[i])) m.qd_rad_s[i] = qd_meas[i];
    }
  }
  /// The joint state as a measurement, the base state zero until base().
  Measurement<S> joints(std::uint8_t arrived, const Vec3<Angle_rad<S>>& q_meas, const Vec3<Rate_rad_s<S>>& qd_meas,
                        Rate_rad_s<S> speed_limit) {
    Measurement<S> m{};
    joints(arrived, q_meas, qd_meas, speed_limit, m);
    return m;
  }
  /// The base state into m (deflection, velocity, acceleration), from the gauge's
  /// deflection y (have_gauge: this SYNC's sample is in) and the model terms mt at m's q, qd.
  void base(Measurement<S>& m, const ModelTerms<S>& mt, bool have_gauge, Deflection_m<S> y) {
    // Imposed force: over the interval that just ended, the drives applied the torque of
    // cycle k-2 (reference qdd_prev_); from now on they apply cycle k-1's (qdd_next_).
    const Force_N<S> w_end = imposed_force_N(mt, qdd_prev_);
    const Force_N<S> w_last = base_.started() ? Force_N<S>(Ratio_1<S>(0.5) * Force_N<S>(w_start_ + w_end)) : w_end;
    const Force_N<S> w_now = imposed_force_N(mt, qdd_next_);
    est_ = base_.update(have_gauge, y, w_last, w_now);
    w_start_ = w_now;
    m.base_deflection_m = est_.deflection_m;
    m.base_velocity_m_s = est_.velocity_m_s;
    m.base_accel_m_s2 = est_.accel_m_s2;
  }
  /// The law's reference acceleration of this cycle (zero after a law fault: the drives
  /// get zero torque).
  void commanded(const Vec3<JointAccel_rad_s2<S>>& qdd_ref, bool fault) {
    qdd_prev_ = qdd_next_;
    qdd_next_ = qdd_ref;
    if (fault) qdd_next_.setZero();
  }

  [[nodiscard]] const LinkBodies<S>& bodies() const { return bodies_; }  ///< compute_model's parameter-only part
  [[nodiscard]] bool ok() const { return ok_; }                          ///< both observer designs usable
  [[nodiscard]] const BaseEstimator<S>& base_estimator() const { return base_; }
  [[nodiscard]] const JointObserver<S>& joint_observer() const { return joints_; }
  [[nodiscard]] const BaseEstimate<S>& estimate() const { return est_; }

 private:
  LinkBodies<S> bodies_;
  BaseEstimator<S> base_{};
  JointObserver<S> joints_{};
  bool ok_ = false;
  BaseEstimate<S> est_{};
  Vec3<JointAccel_rad_s2<S>> qdd_prev_ = Vec3<JointAccel_rad_s2<S>>::Zero();
  Vec3<JointAccel_rad_s2<S>> qdd_next_ = Vec3<JointAccel_rad_s2<S>>::Zero();
  Force_N<S> w_start_ = Force_N<S>(0);
};

}  // namespace flexarm::fw
