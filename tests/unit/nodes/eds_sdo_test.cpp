// The EDS files as the input: a minimal CANopen SDO master, written here from CiA 301
// (raw bytes, no hal codec), reads every object each EDS lists from the emulated nodes
// and checks the value (DefaultValue, $NODEID resolved), the size (DataType) and the
// access type (AccessType: a write of the value read is accepted for rw and refused with
// 0x06010002 for ro / const). So the EDS files and the nodes' tables cannot drift apart.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "../hal/eds_ini.hpp"
#include "flexarm/hal/clock.hpp"
#include "flexarm/hal/memory_can_port.hpp"
#include "flexarm/plant/nodes/emulated_nodes.hpp"

namespace {

using flexarm::hal::CanFrame;
using flexarm::hal::RxFrame;

// ---------------------------------------------------------------- CiA 301 7.2.4.3 (expedited)
constexpr std::uint32_t kSdoRx = 0x600;  // client -> server
constexpr std::uint32_t kSdoTx = 0x580;  // server -> client
constexpr std::uint32_t kAbortReadOnly = 0x06010002;

CanFrame sdo_request(std::uint8_t node, std::uint8_t cmd, std::uint16_t index, std::uint8_t sub, std::uint32_t data) {
  CanFrame f{};
  f.id = kSdoRx + node;
  f.len = 8;
  f.data[0] = cmd;
  f.data[1] = static_cast<std::uint8_t>(index & 0xFF);
  f.data[2] = static_cast<std::uint8_t>(index >> 8);
  f.data[3] = sub;
  for (int i = 0; i < 4; ++i) f.data[4 + i] = static_cast<std::uint8_t>(data >> (8 * i));
  return f;
}
std::uint32_t le32(const CanFrame& f) {
  return static_cast<std::uint32_t>(f.data[4]) | (static_cast<std::uint32_t>(f.data[5]) << 8) |
         (static_cast<std::uint32_t>(f.data[6]) << 16) | (static_cast<std::uint32_t>(f.data[7]) << 24);
}

/// One answer: upload value + size, download ok, or abort code.
struct Answer {
  enum Kind { kNone, kUpload, kDownloadOk, kAbort, kMalformed } kind = kNone;
  std::uint32_t value = 0;  ///< upload data / abort code
  unsigned size = 0;        ///< upload: bytes
};

/// A node under test behind a MemoryCanPort; the master's side is raw frames.
template <class Node> struct Bench {
  flexarm::hal::ManualClock clock;
  flexarm::hal::MemoryCanPort<64> port{clock};
  Node node;
  std::uint8_t id;
  explicit Bench(std::uint8_t n) : node(port, n), id(n) {
    node.poll(0);  // boot-up: pre-operational
    while (port.take_tx()) {
    }
  }
  Answer ask(const CanFrame& req, std::uint16_t index, std::uint8_t sub) {
    node.on_frame(RxFrame{req, clock.now_ns()}, clock.now_ns());
    Answer a;
    while (auto f = port.take_tx()) {
      if (f->id != kSdoTx + id) continue;
      if (f->len != 8 || f->data[1] != (index & 0xFF) || f->data[2] != (index >> 8) || f->data[3] != sub) {
        a.kind = Answer::kMalformed;
        continue;
      }
      const std::uint8_t scs = f->data[0];
      if (scs == 0x80) {
        a = {Answer::kAbort, le32(*f), 0};
      } else if (scs == 0x60) {
        a = {Answer::kDownloadOk, 0, 0};
      } else if ((scs & 0xE3) == 0x43) {  // upload, expedited, size indicated
        a.kind = Answer::kUpload;
        a.size = 4u - ((scs >> 2) & 3u);
        a.value = le32(*f) & (a.size == 4 ? 0xFFFFFFFFu : ((1u << (8 * a.size)) - 1u));
      } else {
        a.kind = Answer::kMalformed;
      }
    }
    return a;
  }
  Answer upload(std::uint16_t index, std::uint8_t sub) { return ask(sdo_request(id, 0x40, index, sub, 0), index, sub); }
  Answer download(std::uint16_t index, std::uint8_t sub, std::uint32_t v, unsigned size) {
    const auto cmd = static_cast<std::uint8_t>(0x23 | ((4u - size) << 2));  // expedited, size indicated
    return ask(sdo_request(id, cmd, index, sub, v), index, sub);
  }
};

/// CiA 301 Table 44 basic types: bytes, signedness.
std::optional<std::pair<unsigned, bool>> type_of(int data_type) {
  switch (data_type) {
    case 0x0002: return std::pair{1u, true};   // INTEGER8
    case 0x0003: return std::pair{2u, true};   // INTEGER16
    case 0x0004: return std::pair{4u, true};   // INTEGER32
    case 0x0005: return std::pair{1u, false};  // UNSIGNED8
    case 0x0006: return std::pair{2u, false};  // UNSIGNED16
    case 0x0007: return std::pair{4u, false};  // UNSIGNED32
    default: return std::nullopt;
  }
}

struct Object {
  std::string section;
  std::uint16_t index;
  std::uint8_t sub;
};
/// Every object the EDS lists ([Mandatory|Optional|ManufacturerObjects]), with its
/// sub-indices ([XXXXsubN]) for records and arrays.
std::vector<Object> listed_objects(const eds::Ini& ini) {
  std::vector<Object> out;
  for (const char* list : {"MANDATORYOBJECTS", "OPTIONALOBJECTS", "MANUFACTUREROBJECTS"}) {
    if (!ini.contains(list)) continue;
    const auto& l = ini.at(list);
    const int n = std::stoi(l.at("SUPPORTEDOBJECTS"), nullptr, 0);
    for (int i = 1; i <= n; ++i) {
      const auto index = static_cast<std::uint16_t>(std::stoul(l.at(std::to_string(i)), nullptr, 0));
      char sec[16];
      std::snprintf(sec, sizeof sec, "%04X", index);
      EXPECT_TRUE(ini.count(sec)) << "listed object " << sec << " has no section";
      if (!ini.contains(sec)) continue;
      if (!ini.at(sec).contains("SUBNUMBER")) {
        out.push_back({sec, index, 0});
        continue;
      }
      int found = 0;
      for (unsigned s = 0; s <= 0xFF; ++s) {
        char ss[24];
        std::snprintf(ss, sizeof ss, "%04XSUB%X", index, s);
        if (!ini.contains(ss)) continue;
        out.push_back({ss, index, static_cast<std::uint8_t>(s)});
        ++found;
      }
      EXPECT_EQ(found, std::stoi(ini.at(sec).at("SUBNUMBER"), nullptr, 0)) << sec;
    }
  }
  return out;
}

template <class Node> void check_eds_over_sdo(const std::string& file, std::uint8_t node) {
  SCOPED_TRACE(file + " node " + std::to_string(node));
  const eds::Ini ini = eds::parse_ini(std::string(FLEXARM_PROTOCOL_DIR) + "/" + file);
  const auto objects = listed_objects(ini);
  ASSERT_FALSE(objects.empty());
  Bench<Node> b(node);
  std::size_t values_checked = 0;
  for (const auto& o : objects) {
    SCOPED_TRACE("[" + o.section + "]");
    const auto& s = ini.at(o.section);
    const auto type = type_of(std::stoi(s.at("DATATYPE"), nullptr, 0));
    ASSERT_TRUE(type) << "unsupported DataType " << s.at("DATATYPE");
    const auto [size, is_signed] = *type;
    const std::string access = eds::trim(s.at("ACCESSTYPE"));
    const Answer up = b.upload(o.index, o.sub);
    if (access == "wo") {
      EXPECT_EQ(up.kind, Answer::kAbort);
      continue;
    }
    ASSERT_EQ(up.kind, Answer::kUpload) << "abort 0x" << std::hex << up.value;
    EXPECT_EQ(up.size, size);
    // Value: the EDS default, except process data (ro + PDO-mappable: live values such as
    // the statusword; the EDS default is the value before the first sample).
    const bool process_value = access == "ro" && s.contains("PDOMAPPING") && s.at("PDOMAPPING") == "1";
    if (!process_value) {
      bool plus_node = false;
      std::int64_t expect = eds::value_of(s.at("DEFAULTVALUE"), plus_node) + (plus_node ? node : 0);
      std::int64_t got = up.value;
      if (is_signed && size < 4 && (up.value >> (8 * size - 1)) != 0) got -= std::int64_t{1} << (8 * size);
      if (is_signed && size == 4) got = static_cast<std::int32_t>(up.value);
      EXPECT_EQ(got, expect);
      ++values_checked;
    }
    // Access: write back what was read.
    const Answer down = b.download(o.index, o.sub, up.value, size);
    if (access == "ro" || access == "const") {
      ASSERT_EQ(down.kind, Answer::kAbort);
      EXPECT_EQ(down.value, kAbortReadOnly);
    } else {
      EXPECT_TRUE(access == "rw" || access == "rww" || access == "rwr") << access;
      EXPECT_EQ(down.kind, Answer::kDownloadOk) << "abort 0x" << std::hex << down.value;
      const Answer again = b.upload(o.index, o.sub);
      EXPECT_EQ(again.kind, Answer::kUpload);
      EXPECT_EQ(again.value, up.value);
    }
  }
  EXPECT_GT(values_checked, objects.size() / 2);
  // And an index the EDS does not list is not there either.
  const Answer none = b.upload(0x2FFF, 0);
  EXPECT_EQ(none.kind, Answer::kAbort);
  EXPECT_EQ(none.value, 0x06020000u);
}

}  // namespace

TEST(EdsOverSdo, EveryDriveObjectReadsAsTheEdsSays) {
  for (std::uint8_t n = 1; n <= 3; ++n) {
    check_eds_over_sdo<flexarm::plant::nodes::EmulatedDrive>("flexarm-drive.eds", n);
  }
}

TEST(EdsOverSdo, EveryGaugeObjectReadsAsTheEdsSays) {
  check_eds_over_sdo<flexarm::plant::nodes::EmulatedGauge>("flexarm-gauge.eds", 4);
}
