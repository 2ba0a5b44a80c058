// SocketCanPort::open() error messages; needs no vcan (runs on the host, label "unit").
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <string>

#include "flexarm/can_bridge/socketcan_port.hpp"

namespace {

using flexarm::can_bridge::SocketCanOptions;
using flexarm::can_bridge::SocketCanPort;

bool kernel_has_can() {
  const int s = ::socket(PF_CAN, SOCK_RAW, 1 /* CAN_RAW */);
  if (s < 0) return false;
  ::close(s);
  return true;
}

TEST(SocketCanOpen, MissingNameIsAnError) {
  auto r = SocketCanPort::open(nullptr);
  EXPECT_FALSE(r);
  EXPECT_NE(r.error.find("no CAN interface name"), std::string::npos) << r.error;
  r = SocketCanPort::open("");
  EXPECT_FALSE(r);
  EXPECT_EQ(r.error_code, EINVAL);
}

TEST(SocketCanOpen, TooLongNameIsNamed) {
  auto r = SocketCanPort::open("a_very_long_interface_name");
  EXPECT_FALSE(r);
  EXPECT_NE(r.error.find("'a_very_long_interface_name'"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("too long"), std::string::npos) << r.error;
}

TEST(SocketCanOpen, FilterOutsideElevenBitsIsRejected) {
  SocketCanOptions o;
  o.filters.push_back({0x800, 0x7FF});
  auto r = SocketCanPort::open("vcan0", o);
  EXPECT_FALSE(r);
  EXPECT_NE(r.error.find("'vcan0'"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("11-bit"), std::string::npos) << r.error;
}

TEST(SocketCanOpen, NonexistentInterfaceMessageNamesItAndTheCause) {
  auto r = SocketCanPort::open("nosuchcan7");
  ASSERT_FALSE(r);
  EXPECT_FALSE(r.port);
  EXPECT_NE(r.error.find("'nosuchcan7'"), std::string::npos) << r.error;
  if (kernel_has_can()) {
    EXPECT_EQ(r.error_code, ENODEV);
    EXPECT_NE(r.error.find("no such network interface"), std::string::npos) << r.error;
  } else {
    // This machine's kernel: CONFIG_CAN unset, socket(PF_CAN) -> EAFNOSUPPORT.
    EXPECT_EQ(r.error_code, EAFNOSUPPORT);
    EXPECT_NE(r.error.find("no SocketCAN support"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("EAFNOSUPPORT"), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("tools/with-vcan"), std::string::npos) << r.error;
  }
  std::printf("  message: %s\n", r.error.c_str());
}

}  // namespace
