# Sourced by tools/lint/{cppcheck,clang-tidy}.sh: the explicit list of translation units
# under static analysis (paths relative to the repository root). A new source file is
# analysed only once it is added here, so work in progress elsewhere cannot break lint.
# tests/unit/lint/all_headers.cpp includes every firmware/, hal/ and canopen_slave header under lint.
# shellcheck shell=bash
lint_firmware_hal_tus=(
  firmware/src/instantiations.cpp
  hal/src/canopen.cpp
  hal/src/canopen_master.cpp
  hal/src/cia402.cpp
  hal/src/pdo.cpp
  hal/src/sdo.cpp
  hal/src/units.cpp
  plant_sim/canopen_slave/src/object_dictionary.cpp
  plant_sim/canopen_slave/src/sdo_server.cpp
  tests/unit/lint/all_headers.cpp
)
# Host-side code linted by cppcheck only (OS and MuJoCo code: not under the embedded
# clang-tidy profile).
lint_host_tus=(
  can_bridge/src/socketcan_port.cpp
  can_bridge/src/filter_drop_counter.cpp
  plant_sim/src/mujoco_plant.cpp
)
