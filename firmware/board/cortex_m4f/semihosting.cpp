#include "semihosting.hpp"

namespace flexarm::board {
namespace {

constexpr std::uint32_t kSysWrite0 = 0x04;
constexpr std::uint32_t kSysExitExtended = 0x20;
constexpr std::uint32_t kAdpStoppedApplicationExit = 0x20026;

std::uint32_t semihost(std::uint32_t op, const void* arg) {
  std::uint32_t ret = 0;
  asm volatile(
      "mov r0, %1\n\t"
      "mov r1, %2\n\t"
      "bkpt 0xAB\n\t"
      "mov %0, r0"
      : "=r"(ret)
      : "r"(op), "r"(arg)
      : "r0", "r1", "memory");
  return ret;
}

}  // namespace

void sh_write0(const char* s) { static_cast<void>(semihost(kSysWrite0, s)); }

void sh_exit(std::uint32_t status) {
  const std::uint32_t block[2] = {kAdpStoppedApplicationExit, status};
  static_cast<void>(semihost(kSysExitExtended, block));
  for (;;) {
    asm volatile("bkpt 0x00");  // not reached under QEMU; stops a debugger on hardware
  }
}

void Line::put(char c) {
  if (n_ < kCap) buf_[n_++] = c;
}

Line& Line::str(const char* s) {
  while (*s != '\0') put(*s++);
  return *this;
}

char* u32_text(char* p, std::uint32_t v) {
  char tmp[10];
  int k = 0;
  do {
    tmp[k++] = static_cast<char>('0' + v % 10U);
    v /= 10U;
  } while (v != 0U);
  while (k > 0) *p++ = tmp[--k];
  return p;
}

char* hex_text(char* p, std::uint32_t v, int digits, bool upper) {
  static constexpr char kLower[] = "0123456789abcdef";
  static constexpr char kUpper[] = "0123456789ABCDEF";
  const char* d = upper ? kUpper : kLower;
  for (int k = digits - 1; k >= 0; --k) *p++ = d[(v >> (4 * k)) & 0xFU];
  return p;
}

Line& Line::hex32(std::uint32_t v) {
  char tmp[8];
  const char* end = hex_text(tmp, v, 8, false);
  for (const char* c = tmp; c != end; ++c) put(*c);
  return *this;
}

Line& Line::u32(std::uint32_t v) {
  char tmp[10];
  const char* end = u32_text(tmp, v);
  for (const char* c = tmp; c != end; ++c) put(*c);
  return *this;
}

Line& Line::i32(std::int32_t v) {
  if (v < 0) {
    put('-');
    return u32(0U - static_cast<std::uint32_t>(v));
  }
  return u32(static_cast<std::uint32_t>(v));
}

Line& Line::fixed(float x, int decimals) {
  if (!(x == x)) return str("nan");
  std::uint32_t scale = 1;
  for (int i = 0; i < decimals; ++i) scale *= 10U;
  const bool neg = x < 0.0F;
  const float ax = neg ? -x : x;
  const auto scaled = static_cast<std::uint32_t>(ax * static_cast<float>(scale) + 0.5F);
  if (neg) put('-');
  u32(scaled / scale);
  if (decimals > 0) {
    put('.');
    std::uint32_t frac = scaled % scale;
    for (std::uint32_t d = scale / 10U; d > 0U; d /= 10U) {
      put(static_cast<char>('0' + frac / d));
      frac %= d;
    }
  }
  return *this;
}

void Line::flush() {
  put('\n');
  buf_[n_] = '\0';
  sh_write0(buf_);
  n_ = 0;
}

}  // namespace flexarm::board
