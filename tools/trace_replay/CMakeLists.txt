# flexarm-trace-replay: host replay of a recorded lock-step bus trace (docs/cross.md "The whole cycle on two boards").
# Needs only the firmware core and hal, so it is also built in a host FLEXARM_FIRMWARE_ONLY tree.
add_executable(flexarm-trace-replay trace_replay.cpp)
target_link_libraries(flexarm-trace-replay PRIVATE flexarm_firmware flexarm_hal flexarm_warnings)
