// flexarm-ctl before the bus: scenario names cannot leave out/, and started as root it
// writes its files without root's rights (issue 11, docs/hil.md "Privileges"). The
// interface 'nosuchcan0' does not exist, so every run ends at the socket (exit 1) after
// the output directory was created.
#include <gtest/gtest.h>
#include <pwd.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "flexarm/test/run_command.hpp"

namespace {

using flexarm::test::Outcome;

class CtlCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("flexarm_ctl_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    std::filesystem::permissions(dir_, std::filesystem::perms::all);  // 0777: any user may create in it
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  Outcome run(const std::string& args, const std::string& prefix = "") const {
    return flexarm::test::run_command(prefix + " " + std::string(FLEXARM_CTL_EXE) + " -q --if nosuchcan0 " + args,
                                      (dir_ / "stderr.txt").string());
  }
  std::filesystem::path dir_;
};

TEST_F(CtlCli, ScenarioNamesWithPathsAreRefused) {
  const std::string cwd = "cd " + dir_.string() + " &&";
  Outcome o = run("fig7-com --set scenario.name=../../escape", cwd);
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_NE(o.err.find("must be non-empty and contain no '/'"), std::string::npos) << o.err;
  const std::string toml = (dir_ / "s.toml").string();
  std::ofstream(toml) << "[scenario]\nname = \"x/../../escape\"\n";
  o = run(toml, cwd);
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out"));
  EXPECT_FALSE(std::filesystem::exists(dir_.parent_path() / "escape-robust"));
}

TEST_F(CtlCli, AsRootWithUserTheOutputsBelongToThatUser) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root";
  const passwd* pw = ::getpwnam("nobody");
  if (pw == nullptr) GTEST_SKIP() << "no user 'nobody'";
  const std::string out = (dir_ / "run").string();
  const Outcome o = run("fig7-com --user nobody --out " + out);
  EXPECT_EQ(o.status, 1) << o.err;  // the missing interface, after the set-up
  EXPECT_NE(o.err.find("nosuchcan0"), std::string::npos) << o.err;
  struct stat st {};
  ASSERT_EQ(::stat(out.c_str(), &st), 0) << o.err;
  EXPECT_EQ(st.st_uid, pw->pw_uid);
  EXPECT_EQ(st.st_gid, pw->pw_gid);
}

TEST_F(CtlCli, AsRootWithoutUserOnlyTheRealTimeCapabilitiesRemain) {
  // Without CAP_DAC_OVERRIDE root cannot create a directory in one that another user
  // owns with mode 0700: proof that the capability is gone before the outputs are made.
  if (::geteuid() != 0) GTEST_SKIP() << "needs root";
  const passwd* pw = ::getpwnam("nobody");
  if (pw == nullptr) GTEST_SKIP() << "no user 'nobody'";
  const std::filesystem::path theirs = dir_ / "theirs";
  std::filesystem::create_directories(theirs);
  ASSERT_EQ(::chown(theirs.c_str(), pw->pw_uid, pw->pw_gid), 0);
  std::filesystem::permissions(theirs, std::filesystem::perms::owner_all);
  const Outcome o = run("fig7-com --out " + (theirs / "run").string());
  EXPECT_EQ(o.status, 1) << o.err;
  EXPECT_NE(o.err.find("cannot create"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("Permission denied"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(theirs / "run"));
}

TEST_F(CtlCli, UnknownUserIsABadFlag) {
  const Outcome o = run("fig7-com --user no-such-user-flexarm --out " + (dir_ / "run").string());
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_NE(o.err.find("--user no-such-user-flexarm: no such user"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "run"));
}

}  // namespace
