// flexarm-sim's command line: configuration errors exit with status 2 and run nothing.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "flexarm/sim/run.hpp"
#include "flexarm/test/run_command.hpp"

namespace {

using flexarm::test::Outcome;
using flexarm::test::slurp;

/// Runs flexarm-sim ARGS; prefix is put before the command (e.g. "cd DIR &&").
Outcome run_cli(const std::string& args, const std::string& dir, const std::string& prefix = "") {
  return flexarm::test::run_command(prefix + " " + std::string(FLEXARM_SIM_EXE) + " " + args, dir + "/stderr.txt",
                                    dir + "/stdout.txt");
}

const std::string kShort = " --set scenario.duration_s=0.3 --set scenario.path_length_m=0.002 --set scenario.hold_s=0 ";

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
  const Outcome o = run_cli("fig7-com --plant model --set kdx=1 --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("'kdx'"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out()));
}

TEST_F(SimCli, OutOfRangeExits2WithRange) {
  const Outcome o = run_cli("fig7-com --plant model --set scenario.path_length_m=5 --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("scenario.path_length_m"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("[0.0001, 1] m"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out()));
}

TEST_F(SimCli, BadFlagsExit2) {
  EXPECT_EQ(run_cli("fig7-com --no-such-flag", dir_.string()).status, 2);
  EXPECT_EQ(run_cli("fig7-com --profile fast", dir_.string()).status, 2);
  EXPECT_EQ(run_cli("fig7-com --transport udp", dir_.string()).status, 2);
  EXPECT_EQ(run_cli("no_such_scenario", dir_.string()).status, 2);
  EXPECT_EQ(run_cli("sweep --durations 3.5", dir_.string()).status, 2);  // --lengths missing
}

TEST_F(SimCli, OldTransportNameCanIsAnErrorNamingTheNewOne) {
  for (const char* args : {"fig7 --transport can", "fig7 --set sim.transport=can"}) {
    const Outcome o = run_cli(std::string(args) + " --out " + out(), dir_.string());
    EXPECT_EQ(o.status, 2) << args;
    EXPECT_NE(o.err.find("renamed 'delayed-quantised'"), std::string::npos) << args << ": " << o.err;
    EXPECT_FALSE(std::filesystem::exists(out())) << args;
  }
}

TEST_F(SimCli, ShortRunWritesOutputs) {
  const Outcome o = run_cli(
      "fig7-com --plant model --set scenario.duration_s=0.3 --set scenario.path_length_m=0.002 --set scenario.hold_s=0 "
      "--out " +
          out(),
      dir_.string());
  EXPECT_EQ(o.status, 0) << o.err;
  EXPECT_TRUE(std::filesystem::exists(out() + "/timeseries.csv"));
  EXPECT_TRUE(std::filesystem::exists(out() + "/summary.json"));
}

TEST_F(SimCli, ScalarFloatRunsFig7AndSaysSoInTheSummary) {
  const Outcome o =
      run_cli("fig7-com --scalar float --transport ideal --set scenario.hold_s=1 --out " + out(), dir_.string());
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
  const Outcome o = run_cli("fig7-com --scalar quad --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("unknown scalar 'quad' (double, float or fixed)"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out()));
  EXPECT_EQ(run_cli("fig7-com --set sim.scalar=half --out " + out(), dir_.string()).status, 2);
  EXPECT_FALSE(std::filesystem::exists(out()));
}

TEST_F(SimCli, FixedScalarRejectsParametersOutsideTheirFormats) {
  // K_p's format Q19.12 holds |x| < 524288; Time_s Q6.25 holds 64 s of control-law time.
  Outcome o = run_cli("fig7-com --scalar fixed --set kp_x=1e6 --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--scalar fixed: kp_x = 1e+06 1/s^2 is outside its fixed-point format Q19.12"),
            std::string::npos)
      << o.err;
  EXPECT_FALSE(std::filesystem::exists(out()));
  o = run_cli("fig7-com --scalar fixed --set scenario.hold_s=70 --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("scenario.duration_s + scenario.hold_s"), std::string::npos) << o.err;
  // The same values are fine in double (kp_x up to 1e7).
  EXPECT_NE(run_cli("fig7-com --set kp_x=1e6 --set scenario.hold_s=0 --out " + out(), dir_.string()).status, 2);
}

TEST_F(SimCli, CanopenTransportRefusesTheModelPlantAndTheSweep) {
  const Outcome o = run_cli("fig7-com --transport canopen --plant model --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("canopen"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out()));
  EXPECT_EQ(
      run_cli("sweep --lengths 0.02 --durations 3.5 --transport canopen --no-progress --out " + out(), dir_.string())
          .status,
      2);
}

// ---- issue 11: bad input and safe file output ------------------------------------------

TEST_F(SimCli, TorqueStepKeepsItsExactValue) {
  // Formerly passed through std::to_string: 1e-7 became "0.000000", i.e. no quantisation.
  const Outcome o = run_cli("fig7-com --torque-step 1e-7 --list", dir_.string());
  EXPECT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.out.find("sim.torque_step_Nm           1e-07 "), std::string::npos) << o.out;
}

TEST_F(SimCli, SweepValuesAreRangeCheckedUnrounded) {
  // 1.0000004 m rounded to 6 decimals is 1 m, inside [0.0001, 1] m: it must still fail,
  // and the message must show the value given.
  const Outcome o = run_cli("sweep --lengths 1.0000004 --durations 3.5 --no-progress --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("= 1.0000004 is out of range [0.0001, 1] m"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out()));
  const Outcome d =
      run_cli("sweep --lengths 0.02 --durations 1000.0000001 --no-progress --out " + out(), dir_.string());
  EXPECT_EQ(d.status, 2);
  EXPECT_NE(d.err.find("1000.0000001"), std::string::npos) << d.err;
}

TEST_F(SimCli, SweepGridIsBounded) {
  // 9991 x 9991 points: refused before anything is allocated (was std::bad_alloc).
  const Outcome o =
      run_cli("sweep --lengths 0:0.0001:0.999 --durations 1:0.1:1000 --no-progress --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("9991 lengths x 9991 durations is more than 10000 points"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out()));
}

TEST_F(SimCli, CountsMustBeIntegers) {
  Outcome o = run_cli("fig7-com --set max_entries=1.5 --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("'max_entries' = 1.5 is a count: it must be an integer"), std::string::npos) << o.err;
  const std::string toml = (dir_ / "c.toml").string();
  std::ofstream(toml) << "[control]\nmax_entries = 2.5\n";
  o = run_cli(toml + " --out " + out(), dir_.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("'max_entries' = 2.5 is a count"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out()));
  EXPECT_EQ(run_cli("fig7-com --set max_entries=2 --list", dir_.string()).status, 0);
}

TEST_F(SimCli, ScenarioNamesCannotLeaveTheOutputDirectory) {
  // The default output directory is out/<scenario.name>-<profile>, relative to the cwd.
  const std::string cwd = "cd " + dir_.string() + " &&";
  for (const char* name : {"../escape", "a/b", "..", "a\\\\b"}) {
    const Outcome o =
        run_cli(std::string("fig7-com --set 'scenario.name=\"") + name + "\"'" + kShort, dir_.string(), cwd);
    EXPECT_EQ(o.status, 2) << name;
    EXPECT_NE(o.err.find("must be non-empty and contain no '/', '\\' or '..'"), std::string::npos) << o.err;
  }
  const std::string toml = (dir_ / "n.toml").string();
  std::ofstream(toml) << "[scenario]\nname = \"../../escape\"\n";
  const Outcome o = run_cli(toml + kShort, dir_.string(), cwd);
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("'../../escape'"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "escape-robust"));
  EXPECT_FALSE(std::filesystem::exists(dir_.parent_path() / "escape-robust"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out"));
}

TEST_F(SimCli, OutputsAreNotWrittenThroughSymlinks) {
  std::filesystem::create_directories(out());
  const std::string victim = (dir_ / "victim.txt").string();
  std::ofstream(victim) << "keep me\n";
  std::filesystem::create_symlink(victim, out() + "/timeseries.csv");
  const Outcome o = run_cli("fig7-com --plant model" + kShort + "--out " + out(), dir_.string());
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("symbolic link"), std::string::npos) << o.err;
  EXPECT_EQ(slurp(victim), "keep me\n");
  EXPECT_FALSE(std::filesystem::exists(out() + "/summary.json"));  // no half-written run
  EXPECT_FALSE(std::filesystem::exists(out() + "/timeseries.csv.incomplete"));
}

TEST_F(SimCli, AWriteErrorExits1AndLeavesNoOutput) {
  // A file size limit of 64 KiB (ulimit -f, 512-byte blocks; SIGXFSZ ignored so that the
  // write fails with EFBIG) stands for a full disk: timeseries.csv is about 150 KB here.
  const Outcome o =
      run_cli("fig7-com --plant model" + kShort + "--out " + out(), dir_.string(), "trap '' XFSZ; ulimit -f 128;");
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("cannot write '" + out() + "/timeseries.csv'"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out() + "/timeseries.csv"));
  EXPECT_FALSE(std::filesystem::exists(out() + "/timeseries.csv.incomplete"));
  EXPECT_FALSE(std::filesystem::exists(out() + "/summary.json"));
}

TEST_F(SimCli, PlotOfADirectoryNamedLikeAnOption) {
  // --out=--help: the plot script must get the directory, not an option; and "plots" is
  // printed only when figures were written.
  const Outcome o =
      run_cli("fig7-com --plant model" + kShort + "--out=--help --plot", dir_.string(), "cd " + dir_.string() + " &&");
  EXPECT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(o.err.find("usage:"), std::string::npos) << o.err;
  bool figures = false;
  for (const auto& e : std::filesystem::directory_iterator(dir_ / "--help")) {
    figures = figures || e.path().extension() == ".png";
  }
  EXPECT_EQ(o.out.find("plots ") != std::string::npos, figures) << o.out << o.err;
}

TEST_F(SimCli, AnInterruptedCanopenRunLeavesThePreviousOutputsIntact) {
  const std::string first = "fig7-com --transport canopen -q" + kShort + "--out " + out();
  const Outcome a = run_cli(first, dir_.string());
  if (a.err.find("not built in") != std::string::npos) GTEST_SKIP() << a.err;
  ASSERT_EQ(a.status, 0) << a.err;
  const std::string names[] = {"truth.csv", "timeseries.csv", "summary.json"};
  std::string before[3];
  for (int i = 0; i < 3; ++i) before[i] = slurp(out() + "/" + names[i]);
  // A long run into the same directory, stopped by SIGINT once its truth log exists.
  const std::string o = out();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    ::execl(FLEXARM_SIM_EXE, FLEXARM_SIM_EXE, "fig7-com", "--transport", "canopen", "-q", "--set",
            "scenario.hold_s=600", "--out", o.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  for (int i = 0; i < 3000 && !std::filesystem::exists(o + "/truth.csv.incomplete"); ++i) ::usleep(10000);
  EXPECT_TRUE(std::filesystem::exists(o + "/truth.csv.incomplete"));
  ::kill(pid, SIGINT);
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFSIGNALED(status) || WIFEXITED(status));
  for (int i = 0; i < 3; ++i) EXPECT_EQ(slurp(out() + "/" + names[i]), before[i]) << names[i];
}

#if defined(__SANITIZE_ADDRESS__)
#define FLEXARM_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FLEXARM_TEST_ASAN 1
#endif
#endif

TEST_F(SimCli, ALongRunStreamsItsCsvInsteadOfKeepingTheSamples) {
#ifdef FLEXARM_TEST_ASAN
  GTEST_SKIP() << "peak RSS is not the program's under ASan (shadow memory, quarantine)";
#endif
  // 300 s of hold: 3e5 samples. Kept in RAM they alone are 3e5 * sizeof(Sample) bytes;
  // streamed, the peak RSS stays below half of that (a bound, not a time).
  const std::string o = out();
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::freopen("/dev/null", "w", stdout);
    ::execl(FLEXARM_SIM_EXE, FLEXARM_SIM_EXE, "fig7-com", "--plant", "model", "-q", "--set", "scenario.hold_s=300",
            "--out", o.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  rusage ru{};
  ASSERT_EQ(::wait4(pid, &status, 0, &ru), pid);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0);
  std::ifstream csv(o + "/timeseries.csv");
  std::size_t rows = 0;
  std::string line;
  while (std::getline(csv, line)) ++rows;
  ASSERT_GT(rows, 300000u);
  const double samples_bytes = static_cast<double>(rows - 1) * static_cast<double>(sizeof(flexarm::sim::Sample));
  const double peak_bytes = static_cast<double>(ru.ru_maxrss) * 1024.0;
  RecordProperty("peak_rss_kib", std::to_string(ru.ru_maxrss));
  EXPECT_LT(peak_bytes, 0.5 * samples_bytes)
      << "peak RSS " << ru.ru_maxrss << " KiB, samples " << samples_bytes / 1024 << " KiB";
}

}  // namespace

namespace {

std::string mc_args(const std::string& extra, const std::string& out) {
  // fig7-com with a 1 s hold: the fold is crossed, each draw costs well under a second.
  return "sweep --monte-carlo 5 --seed 7 --scenario fig7-com --set scenario.hold_s=1 --no-progress -q " + extra +
         " --out " + out;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream is(text);
  for (std::string l; std::getline(is, l);) out.push_back(l);
  return out;
}

}  // namespace

// Shards K/N run the draws i with i % N == K - 1; sweep-merge of all shards, in any
// order, is the unsharded result bit for bit (montecarlo.csv, .md, .json).
TEST_F(SimCli, MonteCarloShardsMergeIntoTheUnshardedResult) {
  const std::string d = dir_.string();
  ASSERT_EQ(run_cli(mc_args("", d + "/all"), d).status, 0);
  for (int k = 1; k <= 3; ++k) {
    ASSERT_EQ(run_cli(mc_args("--shard " + std::to_string(k) + "/3", d + "/s" + std::to_string(k)), d).status, 0);
  }
  EXPECT_EQ(lines_of(slurp(d + "/s2/montecarlo.csv")).size(), 1U + 2U);  // draws 1 and 4
  ASSERT_EQ(run_cli("sweep-merge " + d + "/s3 " + d + "/s1 " + d + "/s2 -q --out " + d + "/merged", d).status, 0);
  for (const char* f : {"montecarlo.csv", "montecarlo.md", "montecarlo.json"}) {
    const std::string a = slurp(d + "/all/" + f);
    EXPECT_FALSE(a.empty()) << f;
    EXPECT_EQ(slurp(d + "/merged/" + f), a) << f;
  }
  const std::vector<std::string> rows = lines_of(slurp(d + "/all/montecarlo.csv"));
  ASSERT_EQ(rows.size(), 6U);
  // The draws differ (each has its own seed and factors).
  EXPECT_NE(rows[1].substr(rows[1].find(',')), rows[2].substr(rows[2].find(',')));
  // A missing or a repeated shard is refused, nothing merged.
  EXPECT_EQ(run_cli("sweep-merge " + d + "/s1 " + d + "/s2 -q --out " + d + "/m2", d).status, 2);
  EXPECT_EQ(run_cli("sweep-merge " + d + "/s1 " + d + "/s1 " + d + "/s2 " + d + "/s3 -q --out " + d + "/m2", d).status,
            2);
  EXPECT_FALSE(std::filesystem::exists(d + "/m2/montecarlo.csv"));
  // One draw reruns alone with the same row; the worker count does not change a row.
  ASSERT_EQ(run_cli(mc_args("--draw 3 --workers 1", d + "/d3"), d).status, 0);
  const std::vector<std::string> one = lines_of(slurp(d + "/d3/montecarlo.csv"));
  ASSERT_EQ(one.size(), 2U);
  EXPECT_EQ(one[1], rows[4]);
  EXPECT_EQ(run_cli(mc_args("--shard 0/3", d + "/bad"), d).status, 2);
  EXPECT_EQ(run_cli(mc_args("--draw 5", d + "/bad"), d).status, 2);
  EXPECT_EQ(run_cli(mc_args("--plant mujoco", d + "/bad"), d).status, 2);
  EXPECT_EQ(run_cli(mc_args("--strategy vs_off", d + "/bad"), d).status, 2);
  EXPECT_EQ(run_cli(mc_args("--lengths 0.03", d + "/bad"), d).status, 2);
  EXPECT_FALSE(std::filesystem::exists(d + "/bad"));
}
