// SocketCAN port against a real vcan (run under tools/with-vcan; see docs/vcan.md).
// One process, one guest boot: every check here shares the same vcan interface.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "flexarm/can_bridge/filter_drop_counter.hpp"
#include "flexarm/can_bridge/socketcan_port.hpp"

namespace {

using flexarm::can_bridge::CanIdFilter;
using flexarm::can_bridge::RxTimestampSource;
using flexarm::can_bridge::SocketCanOptions;
using flexarm::can_bridge::SocketCanPort;
using flexarm::hal::CanBusState;
using flexarm::hal::CanFrame;
using flexarm::hal::RxFrame;

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr ? v : "";
}

std::uint64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
}

void sleep_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

// ---- child processes (can-utils, dumpcap, ip) -------------------------------------
pid_t spawn(const std::vector<std::string>& args, const std::string& stdout_path = {}) {
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  if (!stdout_path.empty()) {
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  }
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

// Exit status, or -1 if it had to be killed after timeout_ms.
int wait_child(pid_t pid, int timeout_ms) {
  const std::uint64_t deadline = mono_ns() + static_cast<std::uint64_t>(timeout_ms) * 1'000'000ULL;
  int st = 0;
  while (true) {
    const pid_t r = waitpid(pid, &st, WNOHANG);
    if (r == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    if (r < 0) return -2;
    if (mono_ns() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &st, 0);
      return -1;
    }
    sleep_ms(5);
  }
}

int run(const std::vector<std::string>& args, int timeout_ms = 20000) {
  const pid_t pid = spawn(args);
  return pid < 0 ? -3 : wait_child(pid, timeout_ms);
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string tmp_path(const std::string& leaf) {
  std::string dir = env("FLEXARM_HIL_OUT_DIR");
  if (dir.empty()) dir = "/tmp";
  return dir + "/" + leaf + "." + std::to_string(getpid());
}

CanFrame make(std::uint32_t id, std::initializer_list<std::uint8_t> bytes, bool fd = false) {
  CanFrame f;
  f.id = id;
  f.fd = fd;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::copy(bytes.begin(), bytes.end(), f.data.begin());
  return f;
}

CanFrame make_n(std::uint32_t id, std::uint8_t len, bool fd, std::uint8_t seed) {
  CanFrame f;
  f.id = id;
  f.fd = fd;
  f.len = len;
  for (std::size_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(seed + 7 * i);
  return f;
}

// candump -L / cansend notation: 123#DEAD, 123#R3, 123##1<data> (FD, flags nibble).
std::string to_candump(const CanFrame& f) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%03X", f.id);
  std::string s = buf;
  if (f.rtr) {
    s += "#R";
    if (f.len != 0) s += static_cast<char>('0' + f.len);
    return s;
  }
  s += f.fd ? "##1" : "#";
  for (std::size_t i = 0; i < f.len; ++i) {
    std::snprintf(buf, sizeof buf, "%02X", f.data[i]);
    s += buf;
  }
  return s;
}

bool iface_is_fd(const std::string& ifname) { return slurp("/sys/class/net/" + ifname + "/mtu").rfind("72", 0) == 0; }

class Hil : public ::testing::Test {
 protected:
  void SetUp() override {
    ifname_ = env("FLEXARM_CAN_IF");
    if (ifname_.empty()) GTEST_SKIP() << "FLEXARM_CAN_IF unset: run under tools/with-vcan";
    fd_if_ = iface_is_fd(ifname_);
  }

  std::unique_ptr<SocketCanPort> open(const SocketCanOptions& o = {}) {
    auto r = SocketCanPort::open(ifname_.c_str(), o);
    EXPECT_TRUE(r) << r.error;
    if (r && !r.port->open_notes().empty()) std::printf("  notes: %s\n", r.port->open_notes().c_str());
    return std::move(r.port);
  }

  // Receive until `count` frames arrived or timeout_ms passed.
  static std::vector<RxFrame> collect(SocketCanPort& p, std::size_t count, int timeout_ms) {
    std::vector<RxFrame> got;
    std::array<RxFrame, 64> buf{};
    const std::uint64_t deadline = mono_ns() + static_cast<std::uint64_t>(timeout_ms) * 1'000'000ULL;
    while (got.size() < count && mono_ns() < deadline) {
      (void)p.wait_readable(20);
      const std::size_t n = p.receive(buf);
      got.insert(got.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
    }
    return got;
  }

  std::string ifname_;
  bool fd_if_ = false;
};

// ---- 1. our frames, as candump sees them -------------------------------------------
TEST_F(Hil, CandumpSeesOurFramesByteForByte) {
  SocketCanOptions o;
  o.want_fd = true;
  auto port = open(o);
  ASSERT_TRUE(port);
  EXPECT_EQ(port->fd_enabled(), fd_if_);

  std::vector<CanFrame> frames = {
      make(0x000, {0x01, 0x00}),
      make(0x080, {0x05}),
      make(0x201, {0x0F, 0x00, 0xE8, 0x03, 0x00, 0x00, 0x7F, 0xFF}),
      make(0x7FF, {}),
      make(0x456, {0xDE, 0xAD, 0xBE, 0xEF, 0x00}),
  };
  CanFrame rtr = make(0x123, {});
  rtr.rtr = true;
  rtr.len = 3;
  frames.push_back(rtr);
  if (fd_if_) {
    frames.push_back(make_n(0x222, 12, true, 1));
    frames.push_back(make_n(0x333, 64, true, 9));
    frames.push_back(make_n(0x334, 7, true, 3));
  }

  const std::string log = tmp_path("candump.log");
  const pid_t cd = spawn({"candump", "-L", ifname_}, log);
  ASSERT_GT(cd, 0);
  // Wait until candump is listening: send a start marker until it shows up.
  const CanFrame start = make(0x7F0, {0xAA});
  bool ready = false;
  // Bounds only a candump that cannot start reaches (an emulated guest on a loaded machine
  // takes seconds to start it): 120 s.
  const std::uint64_t w0 = mono_ns();
  constexpr std::uint64_t kStartBound_ns = 120ULL * 1000000000ULL;
  while (!ready && mono_ns() - w0 < kStartBound_ns) {
    port->send({&start, 1});
    sleep_ms(50);
    ready = slurp(log).find(" 7F0#AA") != std::string::npos;
  }
  ASSERT_TRUE(ready) << "candump never saw the start marker";
  const std::uint64_t t0 = mono_ns();
  EXPECT_EQ(port->send(frames), frames.size());
  const CanFrame end = make(0x7F1, {0x55});
  port->send({&end, 1});
  bool done = false;
  while (!done && mono_ns() - t0 < kStartBound_ns) {
    sleep_ms(20);
    done = slurp(log).find(" 7F1#55") != std::string::npos;
  }
  kill(cd, SIGINT);
  wait_child(cd, 5000);
  std::printf("  %zu frames out and logged by candump in %.1f ms\n", frames.size(),
              static_cast<double>(mono_ns() - t0) / 1e6);
  ASSERT_TRUE(done);

  // Lines between the last start marker and the end marker, interface checked.
  std::vector<std::string> seen;
  std::istringstream in(slurp(log));
  std::string line;
  bool in_window = false;
  while (std::getline(in, line)) {
    const auto sp = line.find(") ");
    ASSERT_NE(sp, std::string::npos) << line;
    const std::string rest = line.substr(sp + 2);
    ASSERT_EQ(rest.rfind(ifname_ + " ", 0), 0U) << line;
    std::string frame = rest.substr(ifname_.size() + 1);
    // The kernel may add CANFD_FDF (0x4) to the flags nibble; compare BRS only.
    const auto dd = frame.find("##");
    if (dd != std::string::npos && dd + 2 < frame.size()) {
      const int nib = std::stoi(frame.substr(dd + 2, 1), nullptr, 16) & ~CANFD_FDF;
      frame[dd + 2] = "0123456789ABCDEF"[nib];
    }
    if (frame == "7F0#AA") {
      seen.clear();
      in_window = true;
      continue;
    }
    if (frame == "7F1#55") break;
    if (in_window) seen.push_back(frame);
  }
  std::vector<std::string> want;
  want.reserve(frames.size());
  for (const auto& f : frames) want.push_back(to_candump(f));
  EXPECT_EQ(seen, want);
  EXPECT_EQ(port->counters().tx_dropped, 0U);
  std::remove(log.c_str());
}

// ---- 2. cansend frames decoded by our port ------------------------------------------
TEST_F(Hil, CansendFramesAreDecoded) {
  SocketCanOptions o;
  o.want_fd = true;
  auto port = open(o);
  ASSERT_TRUE(port);
  EXPECT_EQ(port->timestamp_source(), RxTimestampSource::kKernel);

  std::vector<std::string> args = {"123#DEADBEEF",        "000#0100", "7FF#", "456#R", "456#R5", "12345678#11",
                                   "581#4B41600027000000"};
  std::vector<CanFrame> want = {make(0x123, {0xDE, 0xAD, 0xBE, 0xEF}), make(0x000, {0x01, 0x00}), make(0x7FF, {})};
  CanFrame r0 = make(0x456, {});
  r0.rtr = true;
  CanFrame r5 = r0;
  r5.len = 5;
  want.push_back(r0);
  want.push_back(r5);
  want.push_back(make(0x581, {0x4B, 0x41, 0x60, 0x00, 0x27, 0x00, 0x00, 0x00}));
  if (fd_if_) {
    args.emplace_back("222##1" + std::string("0102030405060708090A0B0C"));
    want.push_back(make(0x222, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12}, true));
  }
  // One cansend process per frame (as a user would); each exec costs ~0.1-0.7 s in UML.
  const std::uint64_t t_before = mono_ns();
  for (const auto& a : args) ASSERT_EQ(run({"cansend", ifname_, a}), 0) << a;
  const auto got = collect(*port, want.size(), 3000);
  const std::uint64_t t_after = mono_ns();
  ASSERT_EQ(got.size(), want.size());
  std::uint64_t prev = 0;
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(got[i].frame, want[i]) << "frame " << i << ": want " << to_candump(want[i]) << " got "
                                     << to_candump(got[i].frame);
    EXPECT_GE(got[i].t_ns, t_before);
    EXPECT_LE(got[i].t_ns, t_after);
    EXPECT_GE(got[i].t_ns, prev);
    prev = got[i].t_ns;
  }
  EXPECT_EQ(port->rx_extended(), 1U);  // 12345678#11: CanFrame is 11-bit only
  EXPECT_EQ(port->counters().rx_filtered, 1U);
}

// ---- 2b. what the kernel filter drops is counted (FilterDropCounter) -------------------
TEST_F(Hil, KernelFilterDropsAreCounted) {
  SocketCanOptions o;
  o.filters = {{0x181, 0x7FF}, {0x080, 0x7FF}};
  auto port = open(o);
  ASSERT_TRUE(port);
  if (!port->kernel_filtering()) GTEST_SKIP() << "no kernel filtering here";
  std::string err;
  std::vector<CanIdFilter> not_counted = o.filters;
  not_counted.push_back({0x201, 0x7FF});  // "our own" transmit id: not a drop
  auto counter = flexarm::can_bridge::FilterDropCounter::open(ifname_.c_str(), not_counted, &err);
  ASSERT_TRUE(counter) << err;
  EXPECT_EQ(counter->count(), 0U);
  auto tx = open();
  ASSERT_TRUE(tx);
  // More dropped frames than the counting socket's queue holds (its drops count too), in
  // batches (the vcan backlog must not drop them before any socket sees them).
  std::uint64_t dropped = 0;
  std::uint64_t kept = 0;
  std::uint64_t own = 0;
  std::uint64_t got = 0;
  std::array<RxFrame, 64> buf{};
  std::vector<CanFrame> batch;
  for (int b = 0; b < 40; ++b) {
    batch.clear();
    for (int i = 0; i < 50; ++i) batch.push_back(make(i % 10 == 0 ? 0x181 : (i % 10 == 1 ? 0x201 : 0x7E0), {1, 2}));
    std::size_t sent = 0;
    for (int tries = 0; sent < batch.size() && tries < 1000; ++tries) {
      sent += tx->send(std::span<const CanFrame>(batch).subspan(sent));
      if (sent < batch.size()) sleep_ms(1);
    }
    ASSERT_EQ(sent, batch.size());
    for (const auto& f : batch) {
      if (f.id == 0x181)
        ++kept;
      else if (f.id == 0x201)
        ++own;
      else
        ++dropped;
    }
    sleep_ms(2);
    for (std::size_t n = 0; (n = port->receive(buf)) > 0;) got += n;
  }
  ASSERT_EQ(run({"cansend", ifname_, "12345678#11"}), 0);  // extended: the port drops it
  ++dropped;
  sleep_ms(50);
  for (std::size_t n = 0; (n = port->receive(buf)) > 0;) got += n;
  const auto c = counter->count();
  ASSERT_TRUE(c);
  std::printf("  %llu dropped by the kernel filter, counted %llu; %llu kept, %llu own\n",
              static_cast<unsigned long long>(dropped), static_cast<unsigned long long>(*c),
              static_cast<unsigned long long>(kept), static_cast<unsigned long long>(own));
  EXPECT_GT(dropped, 1000U);
  EXPECT_EQ(*c, dropped);
  EXPECT_EQ(port->counters().rx_filtered, 0U);  // the kernel dropped them
  EXPECT_EQ(got, kept);
}

// ---- 3. one control cycle captured by dumpcap (decoded by tshark on the host) -----
TEST_F(Hil, CanopenControlCycleCapture) {
  const std::string pcap = env("FLEXARM_HIL_PCAP");
  if (pcap.empty()) GTEST_SKIP() << "FLEXARM_HIL_PCAP unset";
  auto port = open();
  ASSERT_TRUE(port);
  std::remove(pcap.c_str());
  const std::uint64_t t0 = mono_ns();
  const pid_t dc = spawn({"dumpcap", "-q", "-i", ifname_, "-w", pcap});
  ASSERT_GT(dc, 0);
  struct stat st {};
  bool ready = false;
  // dumpcap's start-up (tens of libraries read over 9p, in an emulated guest, on a loaded
  // machine) is not what this test measures: wait up to 180 s, a bound only a dumpcap that
  // cannot start reaches.
  while (!ready && mono_ns() - t0 < 180ULL * 1000000000ULL) {
    sleep_ms(20);
    ready = ::stat(pcap.c_str(), &st) == 0 && st.st_size > 0;
  }
  ASSERT_TRUE(ready) << "dumpcap did not start within 180 s";
  sleep_ms(300);
  const double t_ready = static_cast<double>(mono_ns() - t0) / 1e9;

  // Hand-written CiA 301 / 402 frames of one cycle, three drives (nodes 1..3).
  const std::vector<CanFrame> cycle = {
      make(0x000, {0x01, 0x00}),                                      // NMT start all nodes
      make(0x080, {0x01}),                                            // SYNC, counter 1
      make(0x201, {0x0F, 0x00, 0x2C, 0x01}),                          // RPDO1 n1: cw 0x000F, torque 300
      make(0x202, {0x0F, 0x00, 0xD4, 0xFE}),                          // RPDO1 n2: torque -300
      make(0x203, {0x0F, 0x00, 0x00, 0x00}),                          // RPDO1 n3
      make(0x181, {0x27, 0x06, 0xA0, 0x86, 0x01, 0x00, 0x10, 0x00}),  // TPDO1 n1: sw, pos, torque
      make(0x182, {0x27, 0x06, 0x60, 0x79, 0xFE, 0xFF, 0xF0, 0xFF}),
      make(0x183, {0x27, 0x06, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}),
      make(0x701, {0x05}),  // heartbeat: operational
      make(0x702, {0x05}),
      make(0x703, {0x05}),
      make(0x081, {0x10, 0x82, 0x11, 0x00, 0x00, 0x00, 0x00, 0x00}),  // EMCY n1: 0x8210 PDO length
      make(0x601, {0x40, 0x41, 0x60, 0x00, 0x00, 0x00, 0x00, 0x00}),  // SDO upload 0x6041
      make(0x581, {0x4B, 0x41, 0x60, 0x00, 0x27, 0x06, 0x00, 0x00}),  // SDO response
      make(0x080, {0x02}),                                            // next SYNC, counter 2
  };
  EXPECT_EQ(port->send(cycle), cycle.size());
  sleep_ms(500);
  kill(dc, SIGINT);
  EXPECT_EQ(wait_child(dc, 15000), 0);
  ASSERT_EQ(::stat(pcap.c_str(), &st), 0);
  std::printf("  dumpcap ready after %.2f s, capture done after %.2f s, %lld bytes\n", t_ready,
              static_cast<double>(mono_ns() - t0) / 1e9, static_cast<long long>(st.st_size));
}

// ---- 4. cangen flood: kernel filter and user-space filter side by side --------------
TEST_F(Hil, CangenFloodIsFilteredAndCounted) {
  const std::vector<CanIdFilter> filters = {{0x181, 0x7FF}, {0x182, 0x7FF}, {0x183, 0x7FF},
                                            {0x700, 0x7FC}, {0x080, 0x7FC}, {0x581, 0x7FF}};
  auto want = [&](std::uint32_t id) {
    return std::any_of(filters.begin(), filters.end(),
                       [id](const CanIdFilter& f) { return (id & f.mask) == (f.id & f.mask); });
  };
  SocketCanOptions ko;
  ko.filters = filters;
  ko.rcvbuf_bytes = 1 << 20;
  SocketCanOptions uo = ko;
  uo.kernel_filter = false;  // what qemu-user forces (ENOPROTOOPT)
  auto kport = open(ko);
  auto uport = open(uo);
  ASSERT_TRUE(kport && uport);
  EXPECT_TRUE(kport->kernel_filtering());
  EXPECT_FALSE(uport->kernel_filtering());

  const int n_sff =
      std::atoi(env("FLEXARM_HIL_FLOOD_FRAMES").empty() ? "30000" : env("FLEXARM_HIL_FLOOD_FRAMES").c_str());
  const int n_eff = 500;
  std::uint64_t k_bad = 0;
  std::uint64_t u_bad = 0;
  std::array<RxFrame, 64> buf{};
  auto drain = [&](SocketCanPort& p, std::uint64_t& bad) {
    std::size_t n = 0;
    while ((n = p.receive(buf)) > 0) {
      for (std::size_t i = 0; i < n; ++i) bad += want(buf[i].frame.id) ? 0 : 1;
    }
  };
  const std::uint64_t t0 = mono_ns();
  for (const bool ext : {false, true}) {
    std::vector<std::string> args = {"cangen", ifname_, "-g", "0", "-I", "r",
                                     "-L",     "r",     "-D", "r", "-n", std::to_string(ext ? n_eff : n_sff)};
    if (ext) args.emplace_back("-e");
    const pid_t g = spawn(args);
    ASSERT_GT(g, 0);
    int st = 0;
    while (waitpid(g, &st, WNOHANG) == 0) {
      (void)uport->wait_readable(5);
      drain(*kport, k_bad);
      drain(*uport, u_bad);
    }
    ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << "cangen failed";
  }
  for (int i = 0; i < 10; ++i) {
    sleep_ms(10);
    drain(*kport, k_bad);
    drain(*uport, u_bad);
  }
  const double secs = static_cast<double>(mono_ns() - t0) / 1e9;
  const auto kc = kport->counters();
  const auto uc = uport->counters();
  std::printf(
      "  flood %d+%d frames in %.2f s (%.0f frames/s); user-filter port: %llu kept, "
      "%llu filtered, %llu kernel overflow; kernel-filter port: %llu kept, %llu overflow\n",
      n_sff, n_eff, secs, (n_sff + n_eff) / secs, static_cast<unsigned long long>(uc.rx_frames),
      static_cast<unsigned long long>(uc.rx_filtered), static_cast<unsigned long long>(uport->rx_overflow()),
      static_cast<unsigned long long>(kc.rx_frames), static_cast<unsigned long long>(kport->rx_overflow()));
  EXPECT_EQ(k_bad, 0U);
  EXPECT_EQ(u_bad, 0U);
  // Every frame is accounted for: kept + filtered + dropped by the kernel queue.
  EXPECT_EQ(uc.rx_frames + uc.rx_filtered + uport->rx_overflow(), static_cast<std::uint64_t>(n_sff + n_eff));
  EXPECT_EQ(uport->rx_extended(), static_cast<std::uint64_t>(n_eff));
  EXPECT_EQ(kc.rx_filtered, 0U);  // the kernel dropped them; nothing reached user space
  if (uport->rx_overflow() == 0 && kport->rx_overflow() == 0) {
    EXPECT_EQ(kc.rx_frames, uc.rx_frames);
  }
  EXPECT_GT(uc.rx_filtered, static_cast<std::uint64_t>(n_sff) / 2);

  // Still working afterwards, both directions.
  ASSERT_EQ(run({"cansend", ifname_, "181#C0FFEE"}), 0);
  auto got = collect(*kport, 1, 2000);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].frame, make(0x181, {0xC0, 0xFF, 0xEE}));
  got = collect(*uport, 1, 2000);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].frame, make(0x181, {0xC0, 0xFF, 0xEE}));
  auto tx = open();
  const CanFrame f = make(0x582, {1, 2, 3});  // not in the filter set
  const CanFrame g = make(0x581, {4, 5, 6});
  EXPECT_EQ(tx->send({&f, 1}), 1U);
  EXPECT_EQ(tx->send({&g, 1}), 1U);
  got = collect(*kport, 1, 2000);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].frame, g);
  EXPECT_EQ(kport->bus_state(), CanBusState::kErrorActive);
}

// ---- 5. many frames in one send()/receive() (sendmmsg/recvmmsg batches) ------------
TEST_F(Hil, LargeBatchesInOrder) {
  auto tx = open();
  auto rx = open();
  ASSERT_TRUE(tx && rx);
  constexpr int kFrames = 200;
  std::vector<CanFrame> frames;
  frames.reserve(kFrames);
  for (int i = 0; i < kFrames; ++i) {
    frames.push_back(make_n(0x200 + static_cast<std::uint32_t>(i % 3), static_cast<std::uint8_t>(i % 9), false,
                            static_cast<std::uint8_t>(i)));
  }
  const std::uint64_t t0 = mono_ns();
  EXPECT_EQ(tx->send(frames), frames.size());
  const auto got = collect(*rx, frames.size(), 3000);
  std::printf("  200 frames through sendmmsg/recvmmsg in %.2f ms; SO_SNDBUF %d bytes\n",
              static_cast<double>(mono_ns() - t0) / 1e6, tx->sndbuf_bytes());
  ASSERT_EQ(got.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(got[i].frame, frames[i]) << i;
  EXPECT_EQ(tx->counters().tx_frames, frames.size());
  EXPECT_EQ(rx->counters().rx_frames, frames.size());
  EXPECT_LE(tx->sndbuf_bytes(), 16384) << "SO_SNDBUF should be the kernel minimum";
}

// ---- 6. error frames -> bus state --------------------------------------------------
TEST_F(Hil, ErrorFramesMapToBusState) {
  auto port = open();
  ASSERT_TRUE(port);
  const int s = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  ASSERT_GE(s, 0);
  sockaddr_can a{};
  a.can_family = AF_CAN;
  a.can_ifindex = static_cast<int>(if_nametoindex(ifname_.c_str()));
  ASSERT_EQ(::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  auto inject = [&](std::uint32_t cls, std::uint8_t ctrl) {
    can_frame f{};
    f.can_id = CAN_ERR_FLAG | cls;
    f.len = CAN_ERR_DLC;
    f.data[1] = ctrl;
    ASSERT_EQ(::write(s, &f, sizeof f), static_cast<ssize_t>(sizeof f));
    const std::uint64_t before = port->counters().error_frames;
    std::array<RxFrame, 8> buf{};
    for (int i = 0; i < 100 && port->counters().error_frames == before; ++i) {
      (void)port->wait_readable(20);
      if (port->receive(buf) != 0) ADD_FAILURE() << "error frame returned as data";
    }
  };
  inject(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_WARNING);
  EXPECT_EQ(port->bus_state(), CanBusState::kErrorWarning);
  inject(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE);
  EXPECT_EQ(port->bus_state(), CanBusState::kErrorPassive);
  inject(CAN_ERR_BUSOFF, 0);
  EXPECT_EQ(port->bus_state(), CanBusState::kBusOff);
  inject(CAN_ERR_RESTARTED, 0);
  EXPECT_EQ(port->bus_state(), CanBusState::kErrorActive);
  EXPECT_EQ(port->counters().error_frames, 4U);
  EXPECT_EQ(port->counters().rx_frames, 0U);
  ::close(s);
}

// ---- 7. interface down / up, deleted / re-created -----------------------------------
TEST_F(Hil, InterfaceDownIsReportedAndRecovered) {
  auto port = open();
  ASSERT_TRUE(port);
  EXPECT_EQ(port->bus_state(), CanBusState::kErrorActive);
  const CanFrame f = make(0x201, {0x0F, 0x00});
  ASSERT_EQ(run({"ip", "link", "set", ifname_, "down"}), 0);
  EXPECT_EQ(port->send({&f, 1}), 0U);  // ENETDOWN
  EXPECT_EQ(port->bus_state(), CanBusState::kInterfaceDown);
  EXPECT_NE(port->last_error().find(ifname_), std::string::npos) << port->last_error();
  EXPECT_EQ(port->counters().tx_dropped, 1U);
  std::array<RxFrame, 4> buf{};
  EXPECT_EQ(port->receive(buf), 0U);
  EXPECT_EQ(port->bus_state(), CanBusState::kInterfaceDown);

  ASSERT_EQ(run({"ip", "link", "set", ifname_, "up"}), 0);
  EXPECT_EQ(port->bus_state(), CanBusState::kErrorActive);
  EXPECT_EQ(port->send({&f, 1}), 1U);
  ASSERT_EQ(run({"cansend", ifname_, "181#01"}), 0);
  auto got = collect(*port, 1, 2000);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].frame, make(0x181, {0x01}));
  EXPECT_EQ(port->bus_state(), CanBusState::kErrorActive);

  // Deleted and re-created (driver reload): the port re-binds by name.
  const std::string mode = env("FLEXARM_VCAN_MODE");
  if (mode != "uml" && mode != "netns") return;  // not our interface to delete
  const std::string mtu = fd_if_ ? "72" : "16";
  ASSERT_EQ(run({"ip", "link", "del", ifname_}), 0);
  EXPECT_EQ(port->receive(buf), 0U);
  EXPECT_EQ(port->bus_state(), CanBusState::kInterfaceDown);
  ASSERT_EQ(run({"ip", "link", "add", "dev", ifname_, "type", "vcan"}), 0);
  ASSERT_EQ(run({"ip", "link", "set", ifname_, "mtu", mtu, "up"}), 0);
  EXPECT_EQ(port->receive(buf), 0U);  // re-creates the socket
  EXPECT_EQ(port->bus_state(), CanBusState::kErrorActive);
  ASSERT_EQ(run({"cansend", ifname_, "182#02"}), 0);
  got = collect(*port, 1, 2000);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].frame, make(0x182, {0x02}));
}

// ---- 8. CAN FD opt-in with fallback, and open() errors with PF_CAN available --------
TEST_F(Hil, FdOptInFallsBackOnClassicalInterface) {
  SocketCanOptions o;
  o.want_fd = true;
  auto port = open(o);
  ASSERT_TRUE(port);
  const CanFrame fdf = make_n(0x300, 16, true, 5);
  if (fd_if_) {
    EXPECT_TRUE(port->fd_enabled());
    EXPECT_EQ(port->send({&fdf, 1}), 1U);
  } else {
    EXPECT_FALSE(port->fd_enabled());
    EXPECT_NE(port->open_notes().find("classical"), std::string::npos) << port->open_notes();
    EXPECT_EQ(port->send({&fdf, 1}), 0U);
    EXPECT_EQ(port->counters().tx_dropped, 1U);
  }
  auto plain = open();  // FD not requested: FD frames refused even on an FD interface
  ASSERT_TRUE(plain);
  EXPECT_FALSE(plain->fd_enabled());
  EXPECT_EQ(plain->send({&fdf, 1}), 0U);
}

TEST_F(Hil, OpenErrorsNameTheInterface) {
  auto r = SocketCanPort::open("nosuchcan7");
  EXPECT_FALSE(r);
  EXPECT_NE(r.error.find("'nosuchcan7'"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("no such network interface"), std::string::npos) << r.error;
  EXPECT_EQ(r.error_code, ENODEV);
  r = SocketCanPort::open("lo");
  EXPECT_FALSE(r);
  EXPECT_NE(r.error.find("'lo'"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("not a CAN interface"), std::string::npos) << r.error;
}

}  // namespace
