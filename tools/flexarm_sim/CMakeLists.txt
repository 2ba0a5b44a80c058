# Executables of the offline simulator (an executable folder: nothing includes it).
#   flexarm-sim   : command-line front end of flexarm_simlib (tools/simlib) and
#                   flexarm_sim_canopen (tools/simlib_canopen). See docs/simulator.md.
#   flexarm-fixed : the fixed-point range table and open-loop accuracy (docs/fixed-point.md).
add_executable(flexarm-fixed src/fixed_main.cpp)
target_link_libraries(flexarm-fixed PRIVATE flexarm_simlib flexarm_warnings)

add_executable(flexarm-sim src/main.cpp)
target_link_libraries(flexarm-sim PRIVATE flexarm_simlib flexarm_sim_canopen CLI11::CLI11 flexarm_warnings)
