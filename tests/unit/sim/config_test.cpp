// flexarm-sim configuration: profiles, shipped scenarios, TOML and --set overrides, and
// the errors (unknown name, wrong type, out of range), each naming the parameter.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "flexarm/sim/config.hpp"
#include "flexarm/sim/sweep.hpp"

namespace flexarm::sim {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/// The ConfigError message of f(), or "" if it did not throw.
template <class F> std::string error_of(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return {};
}

#define EXPECT_HAS(msg, part) EXPECT_NE((msg).find(part), std::string::npos) << "message: " << (msg)

TEST(SimConfig, ProfilesSelectControlParams) {
  const SimConfig robust = make_config(Profile::kRobust);
  const SimConfig paper = make_config(Profile::kPaper);
  EXPECT_EQ(robust.control.entry_base_accel_m_s2, fw::robust_profile<double>().entry_base_accel_m_s2);
  EXPECT_EQ(paper.control.entry_base_accel_m_s2, fw::paper_profile<double>().entry_base_accel_m_s2);
  EXPECT_EQ(paper.control.beta_max_inv_kgm3, 0.0);
  EXPECT_EQ(robust.hold_s, 10.0);
}

TEST(SimConfig, ShippedScenariosMatchThePaper) {
  struct Want {
    const char* name;
    double duration;
    fw::Strategy strategy;
  };
  for (const Want& w : {Want{"fig3", 9.0, fw::Strategy::kVibrationSuppressionOn},
                        Want{"fig4", 9.0, fw::Strategy::kVibrationSuppressionOff},
                        Want{"fig6", 3.5, fw::Strategy::kVibrationSuppressionOff},
                        Want{"fig7", 3.5, fw::Strategy::kMomentumConservation},
                        Want{"fig7-com", 3.5, fw::Strategy::kMomentumConservation}}) {
    SimConfig c = make_config(Profile::kRobust);
    apply_toml_file(c, resolve_scenario_path(w.name));
    EXPECT_EQ(c.scenario_name, w.name);
    EXPECT_EQ(c.scenario.duration_s, w.duration) << w.name;
    EXPECT_EQ(c.scenario.strategy, w.strategy) << w.name;
    EXPECT_EQ(c.scenario.path_length_m, 0.028) << w.name;
    EXPECT_EQ(c.hold_s, 10.0) << w.name;
    EXPECT_NEAR(c.scenario.q0_rad[0], 0.0, 1e-15);
    EXPECT_NEAR(c.scenario.q0_rad[1], 20.0 * kDeg, 1e-15);
    EXPECT_NEAR(c.scenario.q0_rad[2], 20.0 * kDeg, 1e-15);
    EXPECT_EQ(c.transport.kind, TransportKind::kIdeal);
  }
}

TEST(SimConfig, SetOverridesByVisitParamsName) {
  SimConfig c = make_config(Profile::kRobust);
  apply_set(c, "kd_x=300");
  apply_set(c, "control.kp_y=1.5e5");
  apply_set(c, "gb = 12.5");
  apply_set(c, "hold_speed=passage");
  apply_set(c, "base_accel_source=1");
  EXPECT_EQ(c.control.kd_x_1_s, 300.0);
  EXPECT_EQ(c.control.kp_y_1_s2, 1.5e5);
  EXPECT_EQ(c.control.gb_Ns_m, 12.5);
  EXPECT_EQ(c.control.hold_speed, fw::HoldSpeed::kPassage);
  EXPECT_EQ(c.control.base_accel_source, fw::BaseAccelSource::kMeasured);
  apply_set(c, "hold_speed=0");
  EXPECT_EQ(c.control.hold_speed, fw::HoldSpeed::kSampled);
}

TEST(SimConfig, SetOverridesScenarioAndSimKeys) {
  SimConfig c = make_config(Profile::kPaper);
  apply_set(c, "scenario.path_length_m=0.05");
  apply_set(c, "scenario.duration_s=4");
  apply_set(c, "scenario.hold_s=2.5");
  apply_set(c, "scenario.strategy=vs_off");
  apply_set(c, "scenario.q0_deg=[0, 30, 25]");
  apply_set(c, "scenario.name=\"my run\"");
  apply_set(c, "sim.transport=delayed-quantised");
  apply_set(c, "sim.torque_step_Nm=1e-3");
  apply_set(c, "sim.plant=model");
  EXPECT_EQ(c.scenario.path_length_m, 0.05);
  EXPECT_EQ(c.scenario.duration_s, 4.0);
  EXPECT_EQ(c.hold_s, 2.5);
  EXPECT_EQ(c.scenario.strategy, fw::Strategy::kVibrationSuppressionOff);
  EXPECT_NEAR(c.scenario.q0_rad[1], 30.0 * kDeg, 1e-15);
  EXPECT_NEAR(c.scenario.q0_rad[2], 25.0 * kDeg, 1e-15);
  EXPECT_EQ(c.scenario_name, "my run");
  EXPECT_EQ(c.transport.kind, TransportKind::kDelayedQuantised);
  EXPECT_EQ(c.transport.torque_step_Nm, 1e-3);
  EXPECT_EQ(c.plant, PlantKind::kModel);
  apply_set(c, "scenario.q0_deg=1,2,3");  // unbracketed list from a shell
  EXPECT_NEAR(c.scenario.q0_rad[2], 3.0 * kDeg, 1e-15);
}

TEST(SimConfig, FileThenSetOrder) {
  SimConfig c = make_config(Profile::kRobust);
  apply_toml_text(c, "[control]\nkd_x = 250\nkm = 150.0\n[scenario]\nduration_s = 5.0\n", "t.toml");
  EXPECT_EQ(c.control.kd_x_1_s, 250.0);  // integer accepted for a real parameter
  EXPECT_EQ(c.control.km_1_s, 150.0);
  EXPECT_EQ(c.scenario.duration_s, 5.0);
  apply_set(c, "kd_x=260");
  EXPECT_EQ(c.control.kd_x_1_s, 260.0);
}

TEST(SimConfigErrors, UnknownNameIsNamed) {
  SimConfig c = make_config(Profile::kRobust);
  std::string m = error_of([&] { apply_set(c, "kdx=1"); });
  EXPECT_HAS(m, "unknown parameter 'kdx'");
  EXPECT_HAS(m, "did you mean 'kd_x'");
  m = error_of([&] { apply_set(c, "scenario.length=0.1"); });
  EXPECT_HAS(m, "unknown parameter 'scenario.length'");
  m = error_of([&] { apply_set(c, "plant.k=1"); });
  EXPECT_HAS(m, "'plant.k'");
  m = error_of([&] { apply_toml_text(c, "[control]\nkd_z = 1.0\n", "f.toml"); });
  EXPECT_HAS(m, "f.toml");
  EXPECT_HAS(m, "'kd_z'");
  m = error_of([&] { apply_toml_text(c, "[controls]\nkd_x = 1.0\n", "f.toml"); });
  EXPECT_HAS(m, "'controls'");
  m = error_of([&] { apply_set(c, "kd_x"); });
  EXPECT_HAS(m, "name=value");
}

TEST(SimConfigErrors, WrongTypeIsNamed) {
  SimConfig c = make_config(Profile::kRobust);
  std::string m = error_of([&] { apply_set(c, "kd_x=fast"); });
  EXPECT_HAS(m, "'kd_x'");
  EXPECT_HAS(m, "expects a number");
  EXPECT_HAS(m, "[0, 10000] 1/s");
  m = error_of([&] { apply_toml_text(c, "[control]\ngb = \"ten\"\n", "f.toml"); });
  EXPECT_HAS(m, "'gb'");
  EXPECT_HAS(m, "a string");
  m = error_of([&] { apply_toml_text(c, "[control]\ngb = true\n", "f.toml"); });
  EXPECT_HAS(m, "'gb'");
  m = error_of([&] { apply_set(c, "hold_speed=0.5"); });
  EXPECT_HAS(m, "'hold_speed'");
  EXPECT_HAS(m, "integer");
  m = error_of([&] { apply_set(c, "scenario.strategy=3"); });
  EXPECT_HAS(m, "'scenario.strategy'");
  m = error_of([&] { apply_set(c, "scenario.strategy=fast"); });
  EXPECT_HAS(m, "'scenario.strategy'");
  EXPECT_HAS(m, "momentum");
  m = error_of([&] { apply_set(c, "scenario.q0_deg=[1, 2]"); });
  EXPECT_HAS(m, "'scenario.q0_deg'");
  m = error_of([&] { apply_set(c, "sim.transport=udp"); });
  EXPECT_HAS(m, "'sim.transport'");
}

TEST(SimConfigErrors, OutOfRangeIsNamedWithRange) {
  SimConfig c = make_config(Profile::kRobust);
  std::string m = error_of([&] { apply_set(c, "kd_x=2e4"); });
  EXPECT_HAS(m, "'kd_x'");
  EXPECT_HAS(m, "out of range [0, 10000] 1/s");
  m = error_of([&] { apply_set(c, "gb=-1"); });
  EXPECT_HAS(m, "'gb'");
  EXPECT_HAS(m, "[0, 1000] Ns/m");
  m = error_of([&] { apply_set(c, "kp_x=nan"); });
  EXPECT_HAS(m, "'kp_x'");
  m = error_of([&] { apply_set(c, "hold_speed=2"); });
  EXPECT_HAS(m, "'hold_speed'");
  EXPECT_HAS(m, "[0, 1]");
  m = error_of([&] { apply_set(c, "scenario.path_length_m=0"); });
  EXPECT_HAS(m, "'scenario.path_length_m'");
  m = error_of([&] { apply_set(c, "scenario.q0_deg=[0, 20, 400]"); });
  EXPECT_HAS(m, "'scenario.q0_deg[2]'");
  m = error_of([&] { apply_toml_text(c, "[scenario]\nhold_s = -1.0\n", "f.toml"); });
  EXPECT_HAS(m, "'scenario.hold_s'");
}

TEST(SimConfigErrors, BadFileChangesNothing) {
  SimConfig c = make_config(Profile::kRobust);
  const double kd = c.control.kd_x_1_s;
  EXPECT_FALSE(error_of([&] { apply_toml_text(c, "[control]\nkd_x = 123.0\nkm = -5.0\n", "f.toml"); }).empty());
  EXPECT_EQ(c.control.kd_x_1_s, kd);
  EXPECT_HAS(error_of([&] { apply_toml_text(c, "[control\nkd_x = 1", "f.toml"); }), "TOML syntax error");
  EXPECT_HAS(error_of([&] { apply_toml_file(c, "/nonexistent/x.toml"); }), "not found");
  EXPECT_HAS(error_of([&] { resolve_scenario_path("fig99"); }), "fig99");
}

TEST(SimConfig, EveryVisitedNameIsSettable) {
  SimConfig c = make_config(Profile::kRobust);
  fw::ControlParams<double> p{};
  fw::visit_params(p, [&](const char* name, double& v, double lo, double hi, const char*) {
    EXPECT_NO_THROW(apply_set(c, std::string(name) + "=" + std::to_string(std::clamp(v, lo, hi)))) << name;
  });
  fw::visit_enum_params(p, [&](const char* name, int&, int lo, int, const char*) {
    EXPECT_NO_THROW(apply_set(c, std::string(name) + "=" + std::to_string(lo))) << name;
  });
  EXPECT_FALSE(describe_parameters(c).empty());
}

TEST(SweepValues, ListsAndRanges) {
  EXPECT_EQ(parse_value_list("3.5,9", "--durations"), (std::vector<double>{3.5, 9.0}));
  const std::vector<double> r = parse_value_list("0.016:0.012:0.052", "--lengths");
  ASSERT_EQ(r.size(), 4U);
  EXPECT_EQ(r[2], 0.04);
  EXPECT_EQ(r[3], 0.052);
  EXPECT_EQ(parse_value_list("0.01,0.02:0.01:0.04", "--lengths").size(), 4U);
  EXPECT_HAS(error_of([] { parse_value_list("0.1,abc", "--lengths"); }), "--lengths");
  EXPECT_HAS(error_of([] { parse_value_list("1:0:2", "--lengths"); }), "step > 0");
}

}  // namespace
TEST(Config, FoldPlanFromTheScenario) {
  SimConfig c = make_config(Profile::kRobust);
  EXPECT_FALSE(fw::fold_plan_active(c.scenario.fold_plan));
  EXPECT_FALSE(c.fold_planner);
  apply_set(c, "scenario.fold_anticipation=0.35,0.1,0");  // unbracketed list from a shell
  EXPECT_EQ(c.scenario.fold_plan.folds, 2U);
  EXPECT_EQ(c.scenario.fold_plan.anticipation[0], 0.35);
  EXPECT_EQ(c.scenario.fold_plan.anticipation[1], 0.1);
  EXPECT_EQ(c.scenario.fold_plan.anticipation[2], 0.0);
  apply_toml_text(c, "[scenario]\nfold_anticipation = []\nfold_planner = true\n", "f.toml");
  EXPECT_FALSE(fw::fold_plan_active(c.scenario.fold_plan));
  EXPECT_TRUE(c.fold_planner);
  std::string m = error_of([&] { apply_set(c, "scenario.fold_anticipation=[0.3]"); });
  EXPECT_HAS(m, "'scenario.fold_anticipation'");
  m = error_of([&] { apply_set(c, "scenario.fold_anticipation=[0.3, 11]"); });
  EXPECT_HAS(m, "'scenario.fold_anticipation[1]'");
  m = error_of([&] { apply_set(c, "scenario.fold_anticipation=[0,0,0,0,0,0,0,0,0,0]"); });
  EXPECT_HAS(m, "2 to 9 numbers");
  m = error_of([&] { apply_set(c, "scenario.fold_planner=2"); });
  EXPECT_HAS(m, "'scenario.fold_planner'");
  EXPECT_HAS(m, "true or false");
}

}  // namespace flexarm::sim
