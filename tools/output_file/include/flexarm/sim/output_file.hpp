// Output files of the host programs (flexarm-sim, flexarm-ctl, flexarm-plant), written so
// that an interrupted or failed run never leaves a file that looks complete, and never
// through a symbolic link (docs/simulator.md "Output files"):
// - a regular file (or a new one) is written as NAME.incomplete, created afresh
//   (O_EXCL | O_NOFOLLOW, any old NAME.incomplete removed first) and renamed onto NAME by
//   commit() once every byte was written and the file closed without error;
// - NAME itself a symbolic link: refused (the link's target is never written);
// - NAME a character device or FIFO (/dev/null, /dev/full, a pipe): written in place,
//   with the same error checks.
// Not committed (error, exception): the destructor removes NAME.incomplete. Killed by a
// signal: NAME.incomplete stays, and NAME is still the previous run's file.
// A live log (kLog: flexarm-ctl's candump.log, followed while it grows and complete up
// to the last frame when the program is killed) is written under NAME itself
// (O_TRUNC | O_NOFOLLOW: still never through a symbolic link).
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <ostream>
#include <string>

namespace flexarm::sim {

class OutputFile {
 public:
  OutputFile();
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  OutputFile(OutputFile&&) = delete;
  OutputFile& operator=(OutputFile&&) = delete;

  enum class Kind : std::uint8_t { kRenamed, kLog };
  /// Opens path for writing as above. Returns an error message ("cannot write 'x': ..."),
  /// empty on success.
  std::string open(const std::string& path, Kind kind = Kind::kRenamed);
  [[nodiscard]] bool is_open() const { return file_ != nullptr; }
  /// The open file (stdio, fully buffered); write errors are kept by the stream and
  /// reported by commit().
  [[nodiscard]] std::FILE* file() const { return file_; }
  /// An ostream on file(); valid while open.
  std::ostream& stream();
  /// Writes the buffer out; false after any write error so far.
  bool flush();
  /// Closes, checks that every write succeeded, renames the temporary file onto the
  /// path. Returns an error message, empty on success; the temporary file is removed on
  /// error.
  std::string commit();
  /// The name the data goes to until commit() (NAME.incomplete, or NAME for devices).
  [[nodiscard]] const std::string& temp_path() const { return temp_; }

 private:
  void discard();
  std::string path_;
  std::string temp_;
  std::FILE* file_ = nullptr;
  bool in_place_ = false;
  struct Buf;
  std::unique_ptr<Buf> buf_;
  std::unique_ptr<std::ostream> os_;
};

/// Writes text to path through an OutputFile. Returns an error message, empty on success.
std::string write_file(const std::string& path, const std::string& text);

}  // namespace flexarm::sim
