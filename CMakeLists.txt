cmake_minimum_required(VERSION 3.25)
project(flexarm VERSION 0.1.0 LANGUAGES CXX)

# flexarm: controller firmware for a redundant 3R arm on a flexible base.
# Folders are either library folders or executable folders (docs/architecture.md).
# Dependencies point one way, and cmake/Layering.cmake checks it at configure time:
#   hal <- firmware <- plant_sim libs, tools/simlib <- can_bridge libs <- tools/simlib_canopen
#   <- executables (can_bridge/ctl, plant_sim/app, tools/flexarm_sim, tools/bench, ...).
# No target links a library defined in another executable's folder; firmware/ and hal/
# link nothing but each other and Eigen, and include no Linux header.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FLEXARM_FIRMWARE_ONLY "Build only the heap-free firmware core and hal (cross builds)" OFF)
option(FLEXARM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FLEXARM_BUILD_BENCHMARKS "Build Google Benchmark targets" ON)

include(cmake/Warnings.cmake)
include(cmake/Embedded.cmake)
include(cmake/Layering.cmake)

# Bit-reproducible floating point between host and target: no FMA contraction anywhere,
# in every target of the tree (docs/interpretation.md, "float determinism"). Global on
# purpose: tests and tools compute reference values that must round like the firmware.
add_compile_options(-ffp-contract=off)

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
  # Bottom-up: every library is defined before the folders that use it.
  add_subdirectory(tools/output_file)
  add_subdirectory(plant_sim)
  add_subdirectory(tools/simlib)
  add_subdirectory(can_bridge)
  add_subdirectory(tools)
  include(cmake/Doxygen.cmake)
  if(FLEXARM_BUILD_TESTS)
    enable_testing()
    find_package(GTest REQUIRED)
    add_subdirectory(tests)
  endif()
endif()

# The dependency direction (cmake/Layering.cmake): checked once every target exists.
flexarm_check_layering()
