# flexarm-ctl: the firmware cycle (fw::Cycle<double>) against a SocketCAN interface
# (docs/hil.md "Controller side"). Linux only; needs flexarm_simlib for the scenario
# configuration and the CSV / JSON recorder.
# flexarm_simlib (tools/) is defined after can_bridge/; linking it by name is resolved at
# generate time.
if(NOT TARGET flexarm_socketcan)
  return()
endif()
add_executable(flexarm-ctl main.cpp)
target_link_libraries(flexarm-ctl PRIVATE flexarm_firmware flexarm_socketcan flexarm_simlib
  CLI11::CLI11 flexarm_warnings)
