// Test-side reading of CiA 306 EDS files (INI): std::string only, nothing from hal/.
// Used by tests/unit/hal/device_files_test.cpp (EDS vs the code tables) and
// tests/unit/nodes/eds_sdo_test.cpp (EDS vs the emulated nodes over SDO).
#pragma once

#include <gtest/gtest.h>

#include <cctype>
#include <cstdint>
#include <fstream>
#include <map>
#include <string>

namespace eds {

/// Section (upper case) -> key (upper case) -> value.
using Ini = std::map<std::string, std::map<std::string, std::string>>;

inline std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  const auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string{} : s.substr(b, e - b + 1);
}
inline std::string upper(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}
inline Ini parse_ini(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  Ini ini;
  std::string line;
  std::string section;
  while (std::getline(in, line)) {
    line = trim(line);
    if (line.empty() || line[0] == ';') continue;
    if (line.front() == '[' && line.back() == ']') {
      section = upper(line.substr(1, line.size() - 2));
      ini[section];
      continue;
    }
    const auto eq = line.find('=');
    if (eq != std::string::npos) ini[section][upper(trim(line.substr(0, eq)))] = trim(line.substr(eq + 1));
  }
  return ini;
}
/// CiA 306 value: decimal, 0x hex, optionally "$NODEID+..." (node-relative).
inline std::int64_t value_of(std::string v, bool& plus_node) {
  plus_node = false;
  const std::string key = "$NODEID+";
  if (upper(v).rfind(key, 0) == 0) {
    plus_node = true;
    v = v.substr(key.size());
  }
  return std::stoll(v, nullptr, 0);
}

}  // namespace eds
