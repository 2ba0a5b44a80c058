#include "flexarm/plant/nodes/sensor_model.hpp"

#include <cmath>

namespace flexarm::plant::nodes {

namespace hu = hal::units;

double Gaussian::uniform01() {
  // 53 random bits -> (0, 1]: never 0, so log() is finite.
  return (static_cast<double>(eng_() >> 11) + 1.0) * (1.0 / 9007199254740992.0);
}

double Gaussian::operator()() {
  if (have_spare_) {
    have_spare_ = false;
    return spare_;
  }
  const double u1 = uniform01();
  const double u2 = uniform01();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double a = 2.0 * hu::kPi * u2;
  spare_ = r * std::sin(a);
  have_spare_ = true;
  return r * std::cos(a);
}

std::int32_t encoder_counts(std::uint32_t counts_per_rev, double q_rad) {
  if (counts_per_rev == 0 || counts_per_rev == hu::kEncoderCountsPerRev) {
    return hu::rad_to_counts(q_rad).raw;
  }
  // Quantise at the encoder's resolution, then express in protocol counts (2^20/rev).
  const double n = std::round(q_rad / (2.0 * hu::kPi) * static_cast<double>(counts_per_rev));
  const double protocol =
      std::round(n * static_cast<double>(hu::kEncoderCountsPerRev) / static_cast<double>(counts_per_rev));
  if (!(protocol == protocol)) return 0;
  if (protocol >= 2147483647.0) return 2147483647;
  if (protocol <= -2147483647.0) return -2147483647;
  return static_cast<std::int32_t>(protocol);
}

hal::pdo::Feedback encode_feedback(const SensorConfig& c, Gaussian& rng, double q_rad, double qd_rad_s,
                                   std::int16_t torque_permille) {
  hal::pdo::Feedback fb{};
  const double q = c.position_noise_rad > 0.0 ? q_rad + c.position_noise_rad * rng() : q_rad;
  const double v = c.velocity_noise_rad_s > 0.0 ? qd_rad_s + c.velocity_noise_rad_s * rng() : qd_rad_s;
  fb.position_counts = encoder_counts(c.encoder_counts_per_rev, q);
  fb.velocity_lsb = hu::rad_s_to_velocity_lsb(v).raw;
  if (c.torque_noise_Nm > 0.0) {
    fb.torque_permille =
        hu::torque_to_permille(hu::permille_to_torque_Nm(torque_permille) + c.torque_noise_Nm * rng()).raw;
  } else {
    fb.torque_permille = torque_permille;  // exactly the applied command (PDO LSB)
  }
  return fb;
}

hal::pdo::Deflection encode_deflection(const SensorConfig& c, Gaussian& rng, double x_m) {
  double x = c.deflection_noise_m > 0.0 ? x_m + c.deflection_noise_m * rng() : x_m;
  const double step = c.gauge_resolution_m;
  if (step > hu::kDeflectionMPerLsb) x = std::round(x / step) * step;
  return hal::pdo::Deflection{hu::m_to_deflection_lsb(x).raw};
}

}  // namespace flexarm::plant::nodes
