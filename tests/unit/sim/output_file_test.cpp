// OutputFile (flexarm/sim/output_file.hpp): renamed when complete, never through a
// symbolic link, write errors reported; live logs under their own name.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "flexarm/sim/output_file.hpp"

namespace flexarm::sim {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

class OutputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("flexarm_output_file_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(OutputFileTest, RenamedOntoTheNameOnlyWhenCommitted) {
  const auto p = dir_ / "a.csv";
  { std::ofstream(p) << "old\n"; }
  {
    OutputFile f;
    ASSERT_EQ(f.open(p.string()), "");
    f.stream() << "new\n";
    ASSERT_TRUE(f.flush());
    EXPECT_EQ(slurp(p), "old\n");  // still the previous file
    EXPECT_EQ(slurp(dir_ / "a.csv.incomplete"), "new\n");
    EXPECT_EQ(f.commit(), "");
  }
  EXPECT_EQ(slurp(p), "new\n");
  EXPECT_FALSE(std::filesystem::exists(dir_ / "a.csv.incomplete"));
  {
    OutputFile f;  // not committed: removed, the old file stays
    ASSERT_EQ(f.open(p.string()), "");
    f.stream() << "lost\n";
  }
  EXPECT_EQ(slurp(p), "new\n");
  EXPECT_FALSE(std::filesystem::exists(dir_ / "a.csv.incomplete"));
}

TEST_F(OutputFileTest, SymbolicLinksAreRefusedInBothKinds) {
  const auto target = dir_ / "target";
  { std::ofstream(target) << "keep\n"; }
  for (const auto kind : {OutputFile::Kind::kRenamed, OutputFile::Kind::kLog}) {
    const auto link = dir_ / "link";
    std::filesystem::remove(link);
    std::filesystem::create_symlink(target, link);
    OutputFile f;
    const std::string e = f.open(link.string(), kind);
    EXPECT_NE(e.find("symbolic link"), std::string::npos) << e;
    EXPECT_FALSE(f.is_open());
  }
  // A planted NAME.incomplete link is removed, not followed.
  std::filesystem::create_symlink(target, dir_ / "b.csv.incomplete");
  OutputFile f;
  ASSERT_EQ(f.open((dir_ / "b.csv").string()), "");
  f.stream() << "b\n";
  EXPECT_EQ(f.commit(), "");
  EXPECT_EQ(slurp(target), "keep\n");
  EXPECT_EQ(slurp(dir_ / "b.csv"), "b\n");
}

TEST_F(OutputFileTest, ALogIsWrittenUnderItsOwnName) {
  const auto p = dir_ / "candump.log";
  OutputFile f;
  ASSERT_EQ(f.open(p.string(), OutputFile::Kind::kLog), "");
  f.stream() << "(1.0) vcan0 080#01\n";
  ASSERT_TRUE(f.flush());
  EXPECT_EQ(slurp(p), "(1.0) vcan0 080#01\n");  // followable while it grows
  EXPECT_EQ(f.commit(), "");
  EXPECT_EQ(slurp(p), "(1.0) vcan0 080#01\n");
}

TEST_F(OutputFileTest, AFullDeviceIsAWriteError) {
  OutputFile f;
  ASSERT_EQ(f.open("/dev/full"), "");  // a character device: written in place
  f.stream() << std::string(1 << 16, 'x');
  const std::string e = f.commit();
  EXPECT_NE(e.find("cannot write '/dev/full'"), std::string::npos) << e;
  EXPECT_NE(e.find("No space left on device"), std::string::npos) << e;
  EXPECT_TRUE(std::filesystem::exists("/dev/full"));  // never renamed over
  EXPECT_NE(write_file("/dev/full", "x"), "");
}

}  // namespace
}  // namespace flexarm::sim
