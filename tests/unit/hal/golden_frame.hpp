// Golden frames written out by hand in the tests: frame(0x181, {0x00, 0x40, ...}).
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>

#include "flexarm/hal/can.hpp"

namespace flexarm::test {

inline hal::CanFrame frame(std::uint32_t id, std::initializer_list<int> bytes) {
  hal::CanFrame f{};
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (int b : bytes) f.data[i++] = static_cast<std::uint8_t>(b);
  return f;
}

}  // namespace flexarm::test
