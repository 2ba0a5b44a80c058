# flexarm_sim_canopen: flexarm-sim --transport canopen. The CANopen controller loop of
# flexarm-ctl (flexarm_ctl_loop, can_bridge/ctl_loop) against the emulated nodes
# (flexarm_plant_nodes, plant_sim/nodes) in one process. A library folder of its own: it
# sits above both flexarm_ctl_loop and flexarm_simlib (docs/architecture.md, "Layers").
add_library(flexarm_sim_canopen STATIC src/canopen_run.cpp)
target_include_directories(flexarm_sim_canopen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flexarm_sim_canopen
  PUBLIC flexarm_simlib
  PRIVATE flexarm_ctl_loop flexarm_plant_nodes flexarm_warnings)
