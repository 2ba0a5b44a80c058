# flexarm_ctl_loop: the host adapter of the firmware controller loop (fw::LockstepRunner,
# firmware/include/flexarm/fw/lockstep_runner.hpp): the loop's configuration from
# sim::SimConfig and the recorder, behind a small Platform interface (wait for frames,
# wall clock, sleep, stop request); OS-free,
# used by flexarm-ctl (SocketCAN, can_bridge/ctl) and by flexarm-sim --transport canopen
# (in-process, tools/simlib_canopen). Library folder; depends on firmware, hal and
# flexarm_simlib (scenario configuration and recorder). docs/hil.md "Controller side".
add_library(flexarm_ctl_loop STATIC ctl_loop.cpp)
target_include_directories(flexarm_ctl_loop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flexarm_ctl_loop PUBLIC flexarm_firmware flexarm_hal flexarm_simlib PRIVATE flexarm_warnings)
