# flexarm-ctl: the controller loop (flexarm_ctl_loop, can_bridge/ctl_loop) against a
# SocketCAN interface (docs/hil.md "Controller side"). Linux only. An executable folder.
if(NOT TARGET flexarm_socketcan)
  return()
endif()
add_executable(flexarm-ctl main.cpp)
target_link_libraries(flexarm-ctl PRIVATE flexarm_ctl_loop flexarm_firmware flexarm_socketcan flexarm_simlib
  CLI11::CLI11 flexarm_warnings)
