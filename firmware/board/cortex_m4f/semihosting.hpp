// ARM semihosting (bkpt 0xAB on M-profile) for the QEMU board image: text output and
// exit with a status. QEMU needs -semihosting-config enable=on,target=native.
// Heap-free, no newlib stdio: every formatter writes into a caller-provided buffer.
#pragma once

#include <cstdint>

namespace flexarm::board {

/// Writes a NUL-terminated string to the host (SYS_WRITE0; QEMU prints it on stderr).
void sh_write0(const char* s);

/// Ends the simulation with the given exit status (SYS_EXIT_EXTENDED,
/// ADP_Stopped_ApplicationExit + subcode: QEMU's own exit status becomes `status`).
[[noreturn]] void sh_exit(std::uint32_t status);

/// The decimal digits of v at p (at most 10, no NUL); returns the end.
char* u32_text(char* p, std::uint32_t v);
/// The low `digits` hex digits of v at p (no NUL); returns the end.
char* hex_text(char* p, std::uint32_t v, int digits, bool upper);

/// Small line builder: append text/numbers, then flush() writes the line.
class Line {
 public:
  Line& str(const char* s);
  Line& hex32(std::uint32_t v);
  Line& u32(std::uint32_t v);
  Line& i32(std::int32_t v);
  /// Fixed-point decimal of x with `decimals` (<= 6) fractional digits (|x| < 2^31/10^d).
  Line& fixed(float x, int decimals);
  void flush();

 private:
  void put(char c);
  static constexpr int kCap = 160;
  char buf_[kCap + 1]{};
  int n_ = 0;
};

}  // namespace flexarm::board
