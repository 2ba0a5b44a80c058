// The device description files in can_bridge/protocol/ agree with the code tables:
// EDS (CiA 306) vs od::drive_entries()/gauge_entries(), DBC vs pdo::Def (COB-IDs, DLCs,
// bit layout, signedness, scaling). Test-side parsing with std::string.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "eds_ini.hpp"
#include "flexarm/hal/canopen.hpp"
#include "flexarm/canopen_slave/object_dictionary.hpp"
#include "flexarm/hal/pdo.hpp"

namespace od = flexarm::slave::od;
namespace pdo = flexarm::hal::pdo;
namespace co = flexarm::hal::canopen;

namespace {
using eds::Ini;
using eds::parse_ini;
using eds::value_of;

std::string section_of(const od::Entry& e, bool compound) {
  char buf[16];
  if (compound)
    std::snprintf(buf, sizeof buf, "%04XSUB%X", e.index, e.sub);
  else
    std::snprintf(buf, sizeof buf, "%04X", e.index);
  return buf;
}
const char* access_of(od::Access a) {
  switch (a) {
    case od::Access::kConst: return "const";
    case od::Access::kRo: return "ro";
    case od::Access::kRw: return "rw";
    case od::Access::kWo: return "wo";
  }
  return "?";
}

void check_eds(const std::string& file, std::span<const od::Entry> entries, int n_rx, int n_tx) {
  const Ini ini = parse_ini(std::string(FLEXARM_PROTOCOL_DIR) + "/" + file);
  ASSERT_FALSE(ini.empty()) << file;
  EXPECT_EQ(ini.at("DEVICEINFO").at("NROFRXPDO"), std::to_string(n_rx));
  EXPECT_EQ(ini.at("DEVICEINFO").at("NROFTXPDO"), std::to_string(n_tx));
  EXPECT_EQ(ini.at("DEVICEINFO").at("BAUDRATE_1000"), "1");
  // CiA 306 [FileInfo]: creation and modification stamps, hh:mm(AM|PM) and mm-dd-yyyy.
  for (const char* k : {"CREATIONTIME", "MODIFICATIONTIME"}) {
    ASSERT_TRUE(ini.at("FILEINFO").count(k)) << file << " lacks " << k;
    unsigned h = 0;
    unsigned m = 0;
    char ap[3] = {};
    EXPECT_EQ(std::sscanf(ini.at("FILEINFO").at(k).c_str(), "%2u:%2u%2[AP]M", &h, &m, ap), 3) << k;
    EXPECT_TRUE(h >= 1 && h <= 12 && m <= 59) << k;
  }
  for (const char* k : {"CREATIONDATE", "MODIFICATIONDATE"}) {
    ASSERT_TRUE(ini.at("FILEINFO").count(k)) << file << " lacks " << k;
    unsigned mo = 0;
    unsigned d = 0;
    unsigned y = 0;
    EXPECT_EQ(std::sscanf(ini.at("FILEINFO").at(k).c_str(), "%2u-%2u-%4u", &mo, &d, &y), 3) << k;
    EXPECT_TRUE(mo >= 1 && mo <= 12 && d >= 1 && d <= 31 && y >= 2000) << k;
  }
  for (const char* k : {"CREATEDBY", "MODIFIEDBY"}) {
    ASSERT_TRUE(ini.at("FILEINFO").count(k)) << file << " lacks " << k;
    EXPECT_FALSE(ini.at("FILEINFO").at(k).empty()) << k;
  }
  std::set<std::uint16_t> indices;
  std::map<std::uint16_t, int> subs;
  for (const auto& e : entries) {
    indices.insert(e.index);
    ++subs[e.index];
  }
  std::size_t checked = 0;
  for (const auto& e : entries) {
    const bool compound = subs[e.index] > 1 || e.sub != 0;
    const std::string sec = section_of(e, compound);
    ASSERT_TRUE(ini.count(sec)) << file << " lacks [" << sec << "]";
    const auto& s = ini.at(sec);
    SCOPED_TRACE(std::string(file).append(" [").append(sec).append("]"));
    EXPECT_EQ(std::stoi(s.at("DATATYPE"), nullptr, 0), static_cast<int>(e.type));
    EXPECT_EQ(s.at("ACCESSTYPE"), access_of(e.access));
    EXPECT_EQ(s.at("PDOMAPPING"), e.pdo_mappable ? "1" : "0");
    bool plus_node = false;
    EXPECT_EQ(value_of(s.at("DEFAULTVALUE"), plus_node), e.default_value);
    EXPECT_EQ(plus_node, e.plus_node);
    if (s.contains("LOWLIMIT")) {
      EXPECT_EQ(std::stoll(s.at("LOWLIMIT"), nullptr, 0), e.min);
    }
    if (s.contains("HIGHLIMIT")) {
      EXPECT_EQ(std::stoll(s.at("HIGHLIMIT"), nullptr, 0), e.max);
    }
    if (compound) {
      char top[8];
      std::snprintf(top, sizeof top, "%04X", e.index);
      ASSERT_TRUE(ini.count(top));
      EXPECT_EQ(std::stoi(ini.at(top).at("SUBNUMBER")), subs[e.index]);
    }
    ++checked;
  }
  EXPECT_EQ(checked, entries.size());
  // No object in the EDS that the code does not have.
  for (const auto& [sec, kv] : ini) {
    if (sec.size() < 4 || (std::isxdigit(static_cast<unsigned char>(sec[0])) == 0) || !kv.contains("OBJECTTYPE"))
      continue;
    const auto idx = static_cast<std::uint16_t>(std::stoul(sec.substr(0, 4), nullptr, 16));
    EXPECT_TRUE(indices.count(idx)) << file << " has extra object " << sec;
  }
}

struct DbcSignal {
  int start, len;
  bool is_signed;
  double factor;
  std::string unit;
};
struct DbcMessage {
  std::string name;
  int dlc;
  std::map<std::string, DbcSignal> signals;
};
std::map<std::uint32_t, DbcMessage> parse_dbc(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::map<std::uint32_t, DbcMessage> out;
  std::string line;
  DbcMessage* cur = nullptr;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string tok;
    ls >> tok;
    if (tok == "BO_") {
      std::uint32_t id = 0;
      std::string name;
      std::string colon_dlc;
      int dlc = 0;
      ls >> id >> name >> dlc;
      if (!name.empty() && name.back() == ':') name.pop_back();
      cur = &out[id];
      cur->name = name;
      cur->dlc = dlc;
    } else if (tok == "SG_" && cur != nullptr) {
      // SG_ name : start|len@1- (factor,offset) [min|max] "unit" receivers
      std::string name;
      std::string colon;
      std::string layout;
      std::string scale;
      std::string range;
      std::string unit;
      ls >> name >> colon >> layout >> scale >> range >> unit;
      DbcSignal s{};
      std::sscanf(layout.c_str(), "%d|%d", &s.start, &s.len);
      s.is_signed = layout.back() == '-';
      EXPECT_NE(layout.find("@1"), std::string::npos) << "little endian (Intel) expected";
      s.factor = std::stod(scale.substr(1));
      s.unit = unit.size() >= 2 ? unit.substr(1, unit.size() - 2) : "";
      cur->signals[name] = s;
    }
  }
  return out;
}
}  // namespace

TEST(DeviceFiles, DriveEdsMatchesObjectDictionary) { check_eds("flexarm-drive.eds", od::drive_entries(), 2, 2); }
TEST(DeviceFiles, GaugeEdsMatchesObjectDictionary) { check_eds("flexarm-gauge.eds", od::gauge_entries(), 0, 1); }

TEST(DeviceFiles, DbcMatchesPdoTables) {
  const auto dbc = parse_dbc(std::string(FLEXARM_PROTOCOL_DIR) + "/flexarm.dbc");
  ASSERT_TRUE(dbc.count(0x080));
  EXPECT_EQ(dbc.at(0x080).dlc, 1);
  struct Use {
    const pdo::Def* def;
    co::NodeId node;
    const char* prefix;
  };
  std::vector<Use> uses;
  for (co::NodeId n : co::kDriveNodeIds) {
    for (const pdo::Def* d : pdo::kDrivePdos) uses.push_back({d, n, "DRIVE"});
  }
  uses.push_back({&pdo::kGaugeTpdo1, co::kGaugeNodeId, "GAUGE"});
  for (const auto& u : uses) {
    const std::uint32_t id = u.def->cob_id(u.node);
    ASSERT_TRUE(dbc.count(id)) << "DBC lacks 0x" << std::hex << id;
    const DbcMessage& m = dbc.at(id);
    SCOPED_TRACE(m.name);
    const std::string expect_name =
        std::string(u.prefix) + (u.node == co::kGaugeNodeId ? "" : std::to_string(u.node)) + "_" + u.def->name;
    EXPECT_EQ(m.name, expect_name);
    EXPECT_EQ(m.dlc, u.def->dlc);
    EXPECT_EQ(m.signals.size(), u.def->n_entries);
    int offset = 0;
    for (std::uint8_t i = 0; i < u.def->n_entries; ++i) {
      const pdo::Entry& e = u.def->entries[i];
      ASSERT_TRUE(m.signals.count(e.name)) << e.name;
      const DbcSignal& s = m.signals.at(e.name);
      EXPECT_EQ(s.start, offset);
      EXPECT_EQ(s.len, e.bits);
      EXPECT_EQ(s.is_signed, e.is_signed);
      EXPECT_NEAR(s.factor, e.si_per_lsb, 1e-12 * e.si_per_lsb) << e.name;
      EXPECT_EQ(s.unit, e.unit);
      offset += e.bits;
    }
  }
  EXPECT_EQ(dbc.size(), 1u + uses.size());  // SYNC + every PDO, nothing else
}
