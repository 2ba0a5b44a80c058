cmake_minimum_required(VERSION 3.25)
project(flexarm VERSION 0.1.0 LANGUAGES CXX)

# flexarm: controller firmware for a redundant 3R arm on a flexible base.
# Dependency direction (enforced by target links, see docs/architecture.md):
#   firmware -> hal interfaces;  can_bridge, plant_sim -> hal codecs.
# firmware/ and hal/ link no OS library and include no Linux header.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FLEXARM_FIRMWARE_ONLY "Build only the heap-free firmware core and hal (cross builds)" OFF)
option(FLEXARM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FLEXARM_BUILD_BENCHMARKS "Build Google Benchmark targets" ON)

include(cmake/Warnings.cmake)
include(cmake/Embedded.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_subdirectory(hal)
add_subdirectory(firmware)
if(FLEXARM_FIRMWARE_ONLY AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(tools/trace_replay)  # the host trace replay needs only firmware + hal
endif()

if(NOT FLEXARM_FIRMWARE_ONLY)
  find_package(mujoco REQUIRED)
  find_package(tomlplusplus REQUIRED)
  find_package(CLI11 REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  add_subdirectory(plant_sim)
  add_subdirectory(can_bridge)
  add_subdirectory(tools)
  if(FLEXARM_BUILD_TESTS)
    enable_testing()
    find_package(GTest REQUIRED)
    add_subdirectory(tests)
  endif()
endif()
