// The firmware's conversions between the HAL's raw bus integers and the controller scalar
// (fw/raw_units.hpp), the double <-> S pair (fw/scalar.hpp) and the member-wise parameter
// conversion (fw/params_convert.hpp). For double the raw conversions must be bit-identical
// to the host-side double conversions of hal/units_si.hpp (what the HAL itself did before
// it handed over integers): the HIL-vs-simulation comparison depends on it.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "flexarm/fw/params_convert.hpp"
#include "flexarm/fw/raw_units.hpp"
#include "flexarm/fw/scalar.hpp"
#include "flexarm/hal/units_si.hpp"

using namespace flexarm;
namespace units = flexarm::hal::units;
namespace fx = flexarm::fx;

namespace {
bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

std::vector<std::int32_t> int32_samples() {
  std::vector<std::int32_t> v{0,       1,        -1,         2,           7,
                              -7,      1000,     -1000,      262144,      1048575,
                              1048576, -1048576, 2147483647, -2147483647, std::numeric_limits<std::int32_t>::min()};
  std::uint32_t x = 12345;
  for (int i = 0; i < 2000; ++i) {  // xorshift: values across the whole range
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    v.push_back(static_cast<std::int32_t>(x));
  }
  return v;
}
}  // namespace

TEST(RawUnits, DoubleIsBitIdenticalToTheHostConversions) {
  for (const std::int32_t c : int32_samples()) {
    ASSERT_TRUE(same_bits(fw::position_rad<double>(c), units::counts_to_rad(c))) << c;
    ASSERT_TRUE(same_bits(fw::deflection_m<double>(c), units::deflection_lsb_to_m(c))) << c;
  }
  for (int i = -32768; i <= 32767; ++i) {
    const auto v = static_cast<std::int16_t>(i);
    ASSERT_TRUE(same_bits(fw::velocity_rad_s<double>(v), units::velocity_lsb_to_rad_s(v))) << i;
    ASSERT_TRUE(same_bits(fw::torque_Nm<double>(v), units::permille_to_torque_Nm(v))) << i;
  }
}

TEST(RawUnits, TorquePermilleMatchesTheHalRoundingAndSaturation) {
  std::vector<double> taus{0.0,
                           -0.0,
                           1e-5,
                           -1e-5,
                           0.5e-5,
                           -0.5e-5,
                           0.49e-5,
                           1.5e-5,
                           -1.5e-5,
                           2.5e-5,
                           0.025,
                           -0.001,
                           0.3,
                           -0.3,
                           0.32767,
                           -0.32767,
                           0.327674,
                           0.327675,
                           0.33,
                           -0.33,
                           0.5,
                           -0.5,
                           1e3,
                           -1e3,
                           std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity(),
                           std::numeric_limits<double>::quiet_NaN()};
  for (int i = -40000; i <= 40000; i += 7) taus.push_back(static_cast<double>(i) * 1e-5 * 1.0000001 + 3e-12);
  for (int i = -33000; i <= 33000; ++i) taus.push_back((static_cast<double>(i) + 0.5) * 1e-5);  // ties
  for (const double t : taus) {
    ASSERT_EQ(fw::torque_permille<double>(t), units::torque_to_permille(t).raw) << t;
  }
  EXPECT_EQ(fw::torque_permille<double>(0.025), 2500);
  EXPECT_EQ(fw::torque_permille<double>(2.5e-5), 3);  // tie away from zero
  EXPECT_EQ(fw::torque_permille<double>(-2.5e-5), -3);
  EXPECT_EQ(fw::torque_permille<double>(1.0), 32767);  // saturated, never the reserved -32768
  EXPECT_EQ(fw::torque_permille<double>(-1.0), -32767);
  EXPECT_EQ(fw::torque_permille<double>(std::numeric_limits<double>::quiet_NaN()), 0);
}

TEST(RawUnits, FloatAgreesWithDoubleToFloatPrecision) {
  for (const std::int32_t c : int32_samples()) {
    const double d = fw::position_rad<double>(c);
    EXPECT_NEAR(static_cast<double>(fw::position_rad<float>(c)), d, 2e-7 * std::abs(d)) << c;
  }
  for (int i = -32767; i <= 32767; i += 13) {
    const auto v = static_cast<std::int16_t>(i);
    const double w = fw::velocity_rad_s<double>(v);
    EXPECT_NEAR(static_cast<double>(fw::velocity_rad_s<float>(v)), w, 2e-7 * std::abs(w)) << i;
    const double t = fw::torque_Nm<double>(v);
    EXPECT_NEAR(static_cast<double>(fw::torque_Nm<float>(v)), t, 2e-7 * std::abs(t)) << i;
  }
  // Commands round to the same LSB except within float's resolution of a tie.
  for (int i = -32767; i <= 32767; i += 3) {
    const float tau = static_cast<float>(i) * 1e-5F + 2.5e-6F * (i % 2 == 0 ? 1.0F : -1.0F);
    EXPECT_LE(std::abs(fw::torque_permille<float>(tau) - fw::torque_permille<double>(static_cast<double>(tau))), 1)
        << tau;
    EXPECT_EQ(fw::torque_permille<float>(static_cast<float>(i) * 1e-5F), i) << i;
  }
  EXPECT_EQ(fw::torque_permille<float>(1.0F), 32767);
  EXPECT_EQ(fw::torque_permille<float>(-1.0F), -32767);
  EXPECT_EQ(fw::torque_permille<float>(std::numeric_limits<float>::quiet_NaN()), 0);
}

namespace {
/// torque_permille's former float/double branch (three range tests), the reference for
/// the one-test form.
template <class T> std::int16_t permille_three_tests(T tau_Nm) {
  constexpr T kLsb = static_cast<T>(units::kTorqueNmPerLsb);
  constexpr T kMax = static_cast<T>(units::kInt16Max);
  const T x = tau_Nm / kLsb;
  if (std::isnan(x)) return 0;
  if (x >= kMax) return units::kInt16Max;
  if (x <= -kMax) return static_cast<std::int16_t>(-units::kInt16Max);
  const T r = x < T(0) ? x - T(0.5) : x + T(0.5);
  return static_cast<std::int16_t>(r);
}
template <class T> void expect_permille_as_three_tests() {
  constexpr T kInf = std::numeric_limits<T>::infinity();
  const T lim = static_cast<T>(units::kInt16Max) * static_cast<T>(units::kTorqueNmPerLsb);
  std::vector<T> taus{T(0),
                      -T(0),
                      kInf,
                      -kInf,
                      std::numeric_limits<T>::quiet_NaN(),
                      -std::numeric_limits<T>::quiet_NaN(),
                      std::numeric_limits<T>::max(),
                      std::numeric_limits<T>::lowest(),
                      std::numeric_limits<T>::denorm_min(),
                      T(1),
                      T(-1)};
  for (const T edge : {lim, -lim, T(0)}) {  // the saturation edges, ulp by ulp
    T up = edge;
    T down = edge;
    for (int i = 0; i < 200; ++i) {
      taus.push_back(up);
      taus.push_back(down);
      up = std::nextafter(up, kInf);
      down = std::nextafter(down, -kInf);
    }
  }
  for (int i = -33000; i <= 33000; ++i) {
    const T t = static_cast<T>(i) * static_cast<T>(units::kTorqueNmPerLsb);
    taus.push_back(t);
    taus.push_back(t + static_cast<T>(0.5e-5));  // near ties
    taus.push_back(std::nextafter(t, kInf));
  }
  for (const T t : taus) ASSERT_EQ(fw::torque_permille<T>(t), permille_three_tests<T>(t)) << t;
}
}  // namespace

TEST(RawUnits, TorquePermilleOneRangeTestIsTheThreeTests) {
  expect_permille_as_three_tests<float>();
  expect_permille_as_three_tests<double>();
}

TEST(RawUnits, FloatTimeConversionIsTheStaticCast) {
  // to_float<float> (time_s' ns -> float without the library's int64 conversion) against
  // static_cast<float>: every bit length, the 2^32 edge, values just off a rounding tie
  // (the sticky bit decides), and a sample across the whole range.
  std::vector<std::uint64_t> ns{0,
                                1,
                                0xFFFFFFFFU,
                                std::uint64_t{1} << 32,
                                (std::uint64_t{1} << 32) + 1,
                                std::numeric_limits<std::uint64_t>::max()};
  for (int b = 0; b < 64; ++b) {
    const std::uint64_t p = std::uint64_t{1} << b;
    for (const std::uint64_t d : {std::uint64_t{0}, std::uint64_t{1}, std::uint64_t{2}, std::uint64_t{3}}) {
      ns.push_back(p + d);
      ns.push_back(p - d);
    }
    if (b >= 25) {
      // (2^24 + 1) * 2^k is a tie between two floats at b = 24 + k + 1 bits; one more
      // low bit breaks it (upward), in any of the bits shifted out.
      const int k = b - 24;
      const std::uint64_t tie = ((std::uint64_t{1} << 24) + 1) << k;
      ns.push_back(tie);
      for (int j = 0; j < k; ++j) ns.push_back(tie | (std::uint64_t{1} << j));
      const std::uint64_t tie_odd = ((std::uint64_t{1} << 24) + 3) << k;  // tie to even: up
      ns.push_back(tie_odd);
      ns.push_back(tie_odd - 1);
    }
  }
  std::uint64_t x = 88172645463325252ULL;
  for (int i = 0; i < 200000; ++i) {  // xorshift64, every magnitude (shifted right by 0..63)
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    ns.push_back(x >> (static_cast<unsigned>(i) % 64U));
  }
  for (std::uint64_t ms = 0; ms <= 100000; ms += 7) ns.push_back(ms * 1000000);
  for (const std::uint64_t n : ns) {
    ASSERT_EQ(std::bit_cast<std::uint32_t>(fw::raw_detail::to_float<float>(n)),
              std::bit_cast<std::uint32_t>(static_cast<float>(n)))
        << n;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(fw::time_s<float>(n)),
              std::bit_cast<std::uint32_t>(static_cast<float>(n) * static_cast<float>(1e-9)))
        << n;
    ASSERT_TRUE(same_bits(fw::time_s<double>(n), static_cast<double>(n) * 1e-9)) << n;
  }
}

TEST(RawUnits, FixedTimeIsTheRoundedQuotientAndSaturatesBeyondItsFormat) {
  // time_s for the fixed family (Time_s: Q6.25) by the inline 64/32 division: the
  // rounded quotient (ns 2^16 + 5^9 / 2) / 5^9 of the plain 64-bit form, flag and all,
  // over 1 ns steps near 0, every millisecond of 70 s, and the edges of the format
  // (2^31 LSB = 64 s) and of the high-word test (a quotient of 2^32).
  using T = fw::Time_s<fw::FixedPoint>;
  const auto plain = [](std::uint64_t ns) {
    if (ns > (std::uint64_t{1} << 46)) return T::from_raw(T::kRawMax + 1);
    return T::from_raw(static_cast<std::int64_t>(((ns << 16) + 1953125 / 2) / 1953125));
  };
  std::vector<std::uint64_t> ns;
  for (std::uint64_t n = 0; n < 5000; ++n) ns.push_back(n);
  for (std::uint64_t ms = 0; ms <= 70000; ++ms) ns.push_back(ms * 1000000);
  for (const std::uint64_t edge : {std::uint64_t{64000000000}, std::uint64_t{128000000000},
                                   (std::uint64_t{1953125} << 16), std::uint64_t{1} << 46}) {
    for (std::uint64_t d = 0; d < 40; ++d) {
      ns.push_back(edge + d);
      ns.push_back(edge - d);
    }
  }
  ns.push_back((std::uint64_t{1} << 46) + 1);
  ns.push_back(std::numeric_limits<std::uint64_t>::max());
  for (const std::uint64_t n : ns) {
    fx::clear_status();
    const T got = fw::time_s<T>(n);
    const bool got_flag = fx::status().overflow;
    fx::clear_status();
    const T want = plain(n);
    ASSERT_EQ(got.raw(), want.raw()) << n;
    ASSERT_EQ(got_flag, fx::status().overflow) << n;
  }
  EXPECT_EQ(fw::time_s<T>(1000000000).raw(), std::int32_t{1} << 25);  // 1 s
}

TEST(ScalarConvert, ArithmeticTypesAreAStaticCast) {
  EXPECT_TRUE(same_bits(fw::to_double(fw::from_double<double>(0.1)), 0.1));
  EXPECT_EQ(fw::from_double<float>(0.1), 0.1F);
  EXPECT_EQ(fw::to_double(0.1F), static_cast<double>(0.1F));
}

TEST(ParamsConvert, EveryControlParameterIsConverted) {
  // Give every tunable parameter its own value, convert, and compare name by name: a
  // field missing from convert_params keeps its default and fails here.
  fw::ControlParams<double> d{};
  double v = 1.0;
  fw::visit_params(d, [&](const char*, double& x, double, double, const char*) { x = (v += 0.37); });
  d.hold_speed = fw::HoldSpeed::kPassage;
  d.base_accel_source = fw::BaseAccelSource::kMeasured;
  fw::ControlParams<float> f = fw::convert_params<float>(d);
  std::vector<std::pair<std::string, double>> want;
  fw::visit_params(d, [&](const char* n, double& x, double, double, const char*) { want.emplace_back(n, x); });
  std::size_t i = 0;
  fw::visit_params(f, [&](const char* n, float& x, double, double, const char*) {
    ASSERT_LT(i, want.size());
    EXPECT_EQ(want[i].first, n);
    EXPECT_EQ(x, static_cast<float>(want[i].second)) << n;
    ++i;
  });
  EXPECT_EQ(i, want.size());
  EXPECT_EQ(f.hold_speed, fw::HoldSpeed::kPassage);
  EXPECT_EQ(f.base_accel_source, fw::BaseAccelSource::kMeasured);
  // S = double: the identity, bit for bit.
  fw::ControlParams<double> dd = fw::convert_params<double>(d);
  i = 0;
  fw::visit_params(dd, [&](const char* n, double& x, double, double, const char*) {
    ASSERT_LT(i, want.size());
    EXPECT_TRUE(same_bits(x, want[i].second)) << n;
    ++i;
  });
  EXPECT_EQ(dd.hold_speed, d.hold_speed);
  EXPECT_EQ(dd.base_accel_source, d.base_accel_source);
}

TEST(ParamsConvert, ArmAndScenario) {
  fw::ArmParams<double> a{};
  a.base_mass_kg = 0.41;
  a.base_stiffness_N_m = 190.5;
  a.base_damping_Ns_m = 0.31;
  a.rod_mass_kg = {0.021, 0.022, 0.023};
  a.distal_mass_kg = {0.281, 0.282, 0.093};
  a.length_m = {0.11, 0.12, 0.13};
  a.rod_com_m = {0.051, 0.052, 0.053};
  a.inertia_about_joint_kgm2 = {0.0131, 0.0132, 0.00301};
  a.joint_damping_Nms_rad = {0.041, 0.042, 0.043};
  const fw::ArmParams<float> f = fw::convert_params<float>(a);
  EXPECT_EQ(f.base_mass_kg, 0.41F);
  EXPECT_EQ(f.base_stiffness_N_m, 190.5F);
  EXPECT_EQ(f.base_damping_Ns_m, 0.31F);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(f.rod_mass_kg[i], static_cast<float>(a.rod_mass_kg[i]));
    EXPECT_EQ(f.distal_mass_kg[i], static_cast<float>(a.distal_mass_kg[i]));
    EXPECT_EQ(f.length_m[i], static_cast<float>(a.length_m[i]));
    EXPECT_EQ(f.rod_com_m[i], static_cast<float>(a.rod_com_m[i]));
    EXPECT_EQ(f.inertia_about_joint_kgm2[i], static_cast<float>(a.inertia_about_joint_kgm2[i]));
    EXPECT_EQ(f.joint_damping_Nms_rad[i], static_cast<float>(a.joint_damping_Nms_rad[i]));
  }
  fw::ScenarioParams<double> s{};
  s.strategy = fw::Strategy::kVibrationSuppressionOff;
  s.q0_rad = fw::Vec3<double>(0.1, 0.2, 0.3);
  s.path_length_m = 0.05;
  s.duration_s = 9.0;
  const fw::ScenarioParams<float> sf = fw::convert_params<float>(s);
  EXPECT_EQ(sf.strategy, fw::Strategy::kVibrationSuppressionOff);
  EXPECT_EQ(sf.q0_rad[0], 0.1F);
  EXPECT_EQ(sf.q0_rad[1], 0.2F);
  EXPECT_EQ(sf.q0_rad[2], 0.3F);
  EXPECT_EQ(sf.path_length_m, 0.05F);
  EXPECT_EQ(sf.duration_s, 9.0F);
}
