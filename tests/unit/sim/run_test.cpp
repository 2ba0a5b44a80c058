// The run loop: determinism, transport in the loop, fault stop, summary fields, CSV shape.
#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>
#include <string>

#include "flexarm/fw/control_law.hpp"
#include "flexarm/sim/recorder.hpp"
#include "flexarm/sim/run.hpp"

namespace flexarm::sim {
namespace {

SimConfig short_fig7(PlantKind plant) {
  SimConfig c = make_config(Profile::kRobust);
  apply_toml_file(c, resolve_scenario_path("fig7-com"));
  c.scenario.duration_s = 0.6;
  c.hold_s = 0.2;
  c.plant = plant;
  return c;
}

std::string csv_of(const RunResult& r) {
  std::ostringstream os;
  write_csv(os, r.samples);
  return os.str();
}

void expect_deterministic(PlantKind plant) {
  const SimConfig c = short_fig7(plant);
  const RunResult a = run_scenario(c);
  const RunResult b = run_scenario(c);
  ASSERT_TRUE(a.ok()) << a.error;
  ASSERT_TRUE(b.ok()) << b.error;
  ASSERT_EQ(a.samples.size(), static_cast<std::size_t>(a.summary.cycles));
  // Runs to the hold after the (re-planned) end of motion.
  EXPECT_NEAR(a.samples.back().t_s, a.summary.motion_time_s + c.hold_s, 1e-3);
  EXPECT_FALSE(a.summary.fault.has_value()) << *a.summary.fault;
  const std::string ca = csv_of(a);
  EXPECT_EQ(ca, csv_of(b));  // bit-identical (shortest round-trip doubles)
  EXPECT_GT(ca.size(), 100000U);
}

TEST(SimRun, DeterministicModelPlant) { expect_deterministic(PlantKind::kModel); }

TEST(SimRun, DeterministicMujocoPlant) {
  if (!mujoco_available()) GTEST_SKIP() << "flexarm_plant not built in";
  expect_deterministic(PlantKind::kMujoco);
}

TEST(SimRun, CanTransportAppliesLastPeriodsQuantisedCommand) {
  SimConfig c = short_fig7(PlantKind::kModel);
  c.transport = TransportConfig{TransportKind::kDelayedQuantised, 1e-4};
  const RunResult r = run_scenario(c);
  ASSERT_TRUE(r.ok());
  ASSERT_GT(r.samples.size(), 10U);
  EXPECT_EQ(r.summary.transport, "delayed-quantised");
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(r.samples[0].tau_applied_Nm[i], 0.0);
  for (std::size_t k = 1; k < r.samples.size(); ++k) {
    for (std::size_t i = 0; i < 3; ++i) {
      ASSERT_EQ(r.samples[k].tau_applied_Nm[i], quantise_torque(r.samples[k - 1].tau_Nm[i], 1e-4)) << k;
    }
  }
  // The ideal transport applies the command itself.
  c.transport.kind = TransportKind::kIdeal;
  const RunResult ideal = run_scenario(c);
  for (const Sample& x : ideal.samples) EXPECT_EQ(x.tau_applied_Nm, x.tau_Nm);
}

TEST(SimRun, StopsCleanlyOnControllerFault) {
  SimConfig c = short_fig7(PlantKind::kModel);
  c.control.torque_limit_Nm = 1e-6;
  const RunResult r = run_scenario(c);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r.summary.fault.has_value());
  EXPECT_EQ(*r.summary.fault, fw::fault_message(fw::Fault::kTorqueLimit));
  ASSERT_TRUE(r.summary.fault_time_s.has_value());
  ASSERT_FALSE(r.samples.empty());
  EXPECT_EQ(r.samples.back().t_s, *r.summary.fault_time_s);
  EXPECT_EQ(r.samples.back().mode, static_cast<int>(fw::Mode::kFault));
  EXPECT_FALSE(r.summary.crossed_cleanly());
  EXPECT_EQ(summary_json(r.summary)["fault"], fw::fault_message(fw::Fault::kTorqueLimit));
}

TEST(SimRun, SummaryHasEveryField) {
  const RunResult r = run_scenario(short_fig7(PlantKind::kModel));
  ASSERT_TRUE(r.ok());
  const nlohmann::json j = summary_json(r.summary);
  for (const char* key : {"scenario",
                          "profile",
                          "peak_base_deflection_m",
                          "rms_base_deflection_m",
                          "peak_base_accel_m_s2",
                          "t_in_s",
                          "t_out_s",
                          "det_a_sign_changes",
                          "max_tip_y_error_m",
                          "final_tip_error_m",
                          "peak_torque_Nm",
                          "peak_torque_rate_Nm_s",
                          "motion_time_s",
                          "final_com_speed_m_s",
                          "fault",
                          "neighbourhood_intervals",
                          "crossed_cleanly",
                          "strategy",
                          "plant",
                          "transport",
                          "control"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["scenario"], "fig7-com");
  EXPECT_EQ(j["profile"], "robust");
  EXPECT_TRUE(j["fault"].is_null());
  ASSERT_TRUE(j["peak_torque_Nm"].is_array());
  EXPECT_EQ(j["peak_torque_Nm"].size(), 3U);
  EXPECT_EQ(j["peak_torque_rate_Nm_s"].size(), 3U);
  EXPECT_GT(j["peak_torque_Nm"][1].get<double>(), 0.0);
  EXPECT_TRUE(j["control"].contains("kd_x"));
  EXPECT_GT(r.summary.peak_base_deflection_m, 0.0);
  EXPECT_GE(r.summary.peak_base_deflection_m, r.summary.rms_base_deflection_m);
}

// flexarm-sim summary reads summary.json back: every view of the summary (text, the
// demo's rows, the Markdown table) is the same from the file as from the run.
TEST(SimRun, SummaryReadBackGivesTheSameViews) {
  const RunResult r = run_scenario(short_fig7(PlantKind::kModel));
  ASSERT_TRUE(r.ok());
  const Summary back = summary_from_json(nlohmann::json::parse(summary_json(r.summary).dump(2)));
  std::ostringstream a;
  std::ostringstream b;
  print_summary(a, r.summary);
  print_summary_rows(a, r.summary);
  print_summary_markdown(a, {r.summary, r.summary});
  print_summary(b, back);
  print_summary_rows(b, back);
  print_summary_markdown(b, {back, back});
  EXPECT_EQ(a.str(), b.str());
  EXPECT_NE(a.str().find("| fig7-com | extension (c = 0.3) | robust | "), std::string::npos) << a.str();
  nlohmann::json broken = summary_json(r.summary);
  broken.erase("peak_torque_Nm");
  try {
    (void)summary_from_json(broken);
    ADD_FAILURE() << "no error for a missing field";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("peak_torque_Nm"), std::string::npos) << e.what();
  }
}

TEST(SimRun, CsvHasHeaderAndOneRowPerCycle) {
  SimConfig c = short_fig7(PlantKind::kModel);
  c.scenario.strategy = fw::Strategy::kVibrationSuppressionOff;  // no re-plan: fixed length
  c.hold_s = 0.0;
  const RunResult r = run_scenario(c);
  std::istringstream is(csv_of(r));
  std::string line;
  std::getline(is, line);
  EXPECT_EQ(line.rfind("t_s,com_vx_m_s,", 0), 0U);
  std::size_t rows = 0;
  while (std::getline(is, line)) {
    ++rows;
    EXPECT_EQ(static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')), csv_columns().size() - 1);
  }
  EXPECT_EQ(rows, r.samples.size());
  EXPECT_EQ(rows, 601U);  // t = 0 .. 0.6 s at 1 kHz
}

TEST(SimRun, NoTimeseriesWhenNotRecorded) {
  SimConfig c = short_fig7(PlantKind::kModel);
  c.scenario.strategy = fw::Strategy::kVibrationSuppressionOff;
  c.record_timeseries = false;
  const RunResult r = run_scenario(c);
  EXPECT_TRUE(r.samples.empty());
  EXPECT_EQ(r.summary.cycles, 801);  // t = 0 .. 0.8 s at 1 kHz
}

}  // namespace
}  // namespace flexarm::sim
