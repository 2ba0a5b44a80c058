// flexarm-plant rejects invalid flags with exit status 2 and a message about the flag
// (issue 11): non-finite numbers, out-of-range values, several interfaces. Every case
// also passes a valid --if, so that only the flag under test can be the reason; a
// parsing that let it through would go on to open the interface (exit 1, not 2).
#include <gtest/gtest.h>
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

Outcome run_plant(const std::string& args) {
  // One file per test process: ctest runs the tests of this binary in parallel.
  const std::string err_path = ::testing::TempDir() + "flexarm_plant_cli_stderr_" + std::to_string(::getpid()) + ".txt";
  return flexarm::test::run_command(std::string(FLEXARM_PLANT_EXE) + " -q " + args, err_path);
}

void expect_refused(const std::string& args, const std::string& message) {
  const Outcome o = run_plant(args);
  EXPECT_EQ(o.status, 2) << args << ": " << o.err;
  EXPECT_NE(o.err.find(message), std::string::npos) << args << ": " << o.err;
}

TEST(PlantCli, Q0MustBeThreeFiniteAngles) {
  for (const char* q : {"inf,0,0", "0,-inf,0", "0,0,nan", "0,20,361", "0,20", "0,20,20,1", "a,b,c"}) {
    expect_refused(std::string("--if nosuchcan0 --q0-deg ") + q, "--q0-deg needs three finite numbers");
  }
}

TEST(PlantCli, BaseDeflectionIsChecked) {
  for (const char* x : {"nan", "inf", "-inf", "3", "1e300"}) {
    expect_refused(std::string("--if nosuchcan0 --base-x0 ") + x, "--base-x0");
  }
}

TEST(PlantCli, TimesThatWouldBeCastToIntegersAreFiniteAndBounded) {
  // NaN or huge doubles cast to uint64 nanoseconds are undefined behaviour.
  for (const char* flag : {"--reaction-ms", "--max-time", "--master-silence-ms", "--gauge-stall-after"}) {
    for (const char* v : {"nan", "inf", "1e300", "-1"}) {
      expect_refused(std::string("--if nosuchcan0 ") + flag + " " + v, std::string(flag) + ": needs a finite number");
    }
  }
  for (const char* flag :
       {"--pos-noise", "--vel-noise", "--torque-noise", "--deflection-noise", "--gauge-resolution"}) {
    expect_refused(std::string("--if nosuchcan0 ") + flag + " nan", std::string(flag) + ": needs a finite number");
  }
}

TEST(PlantCli, WrongInterfaceFormsGetAMessageAboutTheInterface) {
  // These three gave CLI11's "--if: At Most 1 required but received 2".
  expect_refused("--if vcan0 --if vcan1", "--if takes one CAN interface, got 2: 'vcan0', 'vcan1'");
  expect_refused("--if vcan0 vcan1", "--if takes one CAN interface, got 2: 'vcan0', 'vcan1'");
  expect_refused("--if=vcan0 --if=vcan1", "--if takes one CAN interface, got 2: 'vcan0', 'vcan1'");
  expect_refused("--if 'a b'", "CAN interface name 'a b' contains '/', ':' or white space");
  expect_refused("--if abcdefghijklmnop", "is longer than 15 characters");
  expect_refused("--if ''", "no CAN interface");
}

TEST(PlantCli, ValidFlagsGetAsFarAsTheInterface) {
  // Control: the same values in range pass the checks and fail only at the interface.
  const Outcome o = run_plant("--if nosuchcan0 --q0-deg 0,20,20 --base-x0 0.001 --reaction-ms 10 --max-time 1");
  EXPECT_EQ(o.status, 1) << o.err;
  EXPECT_NE(o.err.find("nosuchcan0"), std::string::npos) << o.err;
}

}  // namespace
