// The command-line tests of the executables (flexarm-sim, flexarm-ctl, flexarm-plant) run
// a shell command line and look at its exit status and its output: one helper for all.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace flexarm::test {

struct Outcome {
  int status = -1;  ///< exit status; -1 when the command did not exit normally
  std::string err;  ///< its stderr
  std::string out;  ///< its stdout (empty when not captured)
};

/// The whole file (empty when it cannot be read).
inline std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// Runs `cmd >out_path 2>err_path` in the shell (out_path empty: stdout to /dev/null).
inline Outcome run_command(const std::string& cmd, const std::string& err_path, const std::string& out_path = "") {
  const std::string full = cmd + " >" + (out_path.empty() ? std::string("/dev/null") : out_path) + " 2>" + err_path;
  const int rc = std::system(full.c_str());
  Outcome o;
  o.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  o.err = slurp(err_path);
  if (!out_path.empty()) o.out = slurp(out_path);
  return o;
}

}  // namespace flexarm::test
