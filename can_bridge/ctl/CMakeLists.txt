# flexarm_ctl_loop: the controller loop (fw::Startup + fw::Cycle<double> + recorder) behind a
# small Platform interface (wait for frames, wall clock, sleep, stop request); OS-free,
# used by flexarm-ctl (SocketCAN) and by flexarm-sim --transport canopen (in-process).
# flexarm-ctl: that loop against a SocketCAN interface (docs/hil.md "Controller side").
# Linux only; needs flexarm_simlib for the scenario configuration and the CSV / JSON recorder.
# flexarm_simlib (tools/) is defined after can_bridge/; linking it by name is resolved at
# generate time.
add_library(flexarm_ctl_loop STATIC ctl_loop.cpp)
target_include_directories(flexarm_ctl_loop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flexarm_ctl_loop PUBLIC flexarm_firmware flexarm_hal flexarm_simlib PRIVATE flexarm_warnings)

if(NOT TARGET flexarm_socketcan)
  return()
endif()
add_executable(flexarm-ctl main.cpp)
target_link_libraries(flexarm-ctl PRIVATE flexarm_ctl_loop flexarm_firmware flexarm_socketcan flexarm_simlib
  CLI11::CLI11 flexarm_warnings)
