// flexarm-sim's command line: configuration errors exit with status 2 and run nothing.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

struct Outcome {
  int status = -1;
  std::string err;
};

Outcome run_cli(const std::string& args, const std::string& dir) {
  const std::string err_path = dir + "/stderr.txt";
  const std::string cmd = std::string(FLEXARM_SIM_EXE) + " " + args + " >/dev/null 2>" + err_path;
  const int rc = std::system(cmd.c_str());
  Outcome o;
  o.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  std::ifstream f(err_path);
  std::ostringstream ss;
  ss << f.rdbuf();
  o.err = ss.str();
  return o;
}

class SimCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("flexarm_sim_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string out() const { return (dir_ / "run").string(); }
  std::filesystem::path dir_;
};

TEST_F(SimCli, UnknownParameterExits2AndRunsNothing) {
  const Outcome o = run_cli("fig7 --plant model --set kdx=1 --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("'kdx'"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out()));
}

TEST_F(SimCli, OutOfRangeExits2WithRange) {
  const Outcome o = run_cli("fig7 --plant model --set scenario.path_length_m=5 --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("scenario.path_length_m"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("[0.0001, 1] m"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out()));
}

TEST_F(SimCli, BadFlagsExit2) {
  EXPECT_EQ(run_cli("fig7 --no-such-flag", dir_.string()).status, 2);
  EXPECT_EQ(run_cli("fig7 --profile fast", dir_.string()).status, 2);
  EXPECT_EQ(run_cli("fig7 --transport udp", dir_.string()).status, 2);
  EXPECT_EQ(run_cli("no_such_scenario", dir_.string()).status, 2);
  EXPECT_EQ(run_cli("sweep --durations 3.5", dir_.string()).status, 2);  // --lengths missing
}

TEST_F(SimCli, ShortRunWritesOutputs) {
  const Outcome o = run_cli("fig7 --plant model --set scenario.duration_s=0.3 --set scenario.path_length_m=0.002 --set scenario.hold_s=0 --out " + out(),
                            dir_.string());
  EXPECT_EQ(o.status, 0) << o.err;
  EXPECT_TRUE(std::filesystem::exists(out() + "/timeseries.csv"));
  EXPECT_TRUE(std::filesystem::exists(out() + "/summary.json"));
}

TEST_F(SimCli, ScalarFloatRunsFig7AndSaysSoInTheSummary) {
  const Outcome o = run_cli("fig7 --scalar float --transport ideal --set scenario.hold_s=1 --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 0) << o.err;  // 0: no fault
  std::ifstream f(out() + "/summary.json");
  ASSERT_TRUE(f.good());
  std::ostringstream ss;
  ss << f.rdbuf();
  const std::string js = ss.str();
  EXPECT_NE(js.find("\"scalar\": \"float\""), std::string::npos) << js;
  EXPECT_NE(js.find("\"fault\": null"), std::string::npos) << js;
  EXPECT_NE(js.find("\"crossed_cleanly\": true"), std::string::npos) << js;
}

TEST_F(SimCli, UnknownScalarExits2AndRunsNothing) {
  const Outcome o = run_cli("fig7 --scalar quad --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("unknown scalar 'quad' (double, float or fixed)"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out()));
  EXPECT_EQ(run_cli("fig7 --set sim.scalar=half --out " + out(), dir_.string()).status, 2);
  EXPECT_FALSE(std::filesystem::exists(out()));
}

TEST_F(SimCli, FixedScalarRejectsParametersOutsideTheirFormats) {
  // K_p's format Q19.12 holds |x| < 524288; Time_s Q6.25 holds 64 s of control-law time.
  Outcome o = run_cli("fig7 --scalar fixed --set kp_x=1e6 --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--scalar fixed: kp_x = 1e+06 1/s^2 is outside its fixed-point format Q19.12"), std::string::npos)
      << o.err;
  EXPECT_FALSE(std::filesystem::exists(out()));
  o = run_cli("fig7 --scalar fixed --set scenario.hold_s=70 --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("scenario.duration_s + scenario.hold_s"), std::string::npos) << o.err;
  // The same values are fine in double (kp_x up to 1e7).
  EXPECT_NE(run_cli("fig7 --set kp_x=1e6 --set scenario.hold_s=0 --out " + out(), dir_.string()).status, 2);
}

TEST_F(SimCli, CanopenTransportRefusesTheModelPlantAndTheSweep) {
  const Outcome o = run_cli("fig7 --transport canopen --plant model --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("canopen"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out()));
  EXPECT_EQ(run_cli("sweep --lengths 0.02 --durations 3.5 --transport canopen --no-progress --out " + out(),
                    dir_.string()).status, 2);
}

}  // namespace
