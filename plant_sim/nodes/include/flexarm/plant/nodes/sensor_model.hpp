// Sensor realism of the emulated nodes: encoder resolution, velocity / torque / deflection
// quantisation to the PDO LSBs, seeded Gaussian noise, measurement delay. Defaults are
// noise-free and at the protocol's own resolution (docs/hil.md "Plant side").
// Heap-free; deterministic (std::mt19937_64 is fully specified by the standard, the
// Gaussian is our own Box-Muller, so reruns are bit-identical on every platform).
#pragma once

#include <cstdint>
#include <random>

#include "flexarm/hal/pdo.hpp"
#include "flexarm/hal/units_si.hpp"

namespace flexarm::plant::nodes {

struct SensorConfig {
  /// Resolution of the emulated joint encoder (counts per joint revolution). The value is
  /// quantised at this resolution, then expressed in protocol counts (0x608F: 2^20/rev).
  /// Default: the protocol's own 1048576 (1 count = 5.992e-6 rad).
  std::uint32_t encoder_counts_per_rev = hal::units::kEncoderCountsPerRev;
  /// Strain-gauge quantisation step [m]; default the PDO LSB 1 nm (0x2101).
  double gauge_resolution_m = hal::units::kDeflectionMPerLsb;
  /// Standard deviations of additive Gaussian noise (0 = off, the default).
  double position_noise_rad = 0.0;
  double velocity_noise_rad_s = 0.0;
  double torque_noise_Nm = 0.0;  ///< on 0x6077 torque actual (measurement only)
  double deflection_noise_m = 0.0;
  /// Extra transport delay in control periods: the TPDOs sent at SYNC k carry the sample
  /// taken at SYNC k - d (d = 0: the state at this SYNC). At most kMaxDelayPeriods.
  std::uint32_t delay_periods = 0;
  std::uint64_t seed = 1;  ///< RNG seed (noise)

  static constexpr std::uint32_t kMaxDelayPeriods = 63;
  [[nodiscard]] bool noise_free() const {
    return position_noise_rad == 0.0 && velocity_noise_rad_s == 0.0 && torque_noise_Nm == 0.0 &&
           deflection_noise_m == 0.0;
  }
};

/// Seeded standard normal source (Box-Muller over mt19937_64, both values used).
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : eng_(seed) {}
  double operator()();
  void reseed(std::uint64_t seed) {
    eng_.seed(seed);
    have_spare_ = false;
  }

 private:
  double uniform01();  ///< (0, 1]
  std::mt19937_64 eng_;
  double spare_ = 0.0;
  bool have_spare_ = false;
};

/// One joint's true state -> the integers of TPDO1.
hal::pdo::Feedback encode_feedback(const SensorConfig& c, Gaussian& rng, double q_rad, double qd_rad_s,
                                   std::int16_t torque_permille);
/// True base deflection -> the integer of the gauge TPDO1.
hal::pdo::Deflection encode_deflection(const SensorConfig& c, Gaussian& rng, double x_m);
/// Position quantised by the encoder, in protocol counts (no noise).
std::int32_t encoder_counts(std::uint32_t counts_per_rev, double q_rad);

}  // namespace flexarm::plant::nodes
