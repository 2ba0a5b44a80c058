# Host tools with a CMake target, listed explicitly (cmake/Subdirs.cmake).
#   simlib          library flexarm_simlib: added by the top level, before can_bridge/
#   output_file     library flexarm_output_file: added by the top level, before plant_sim/
#   simlib_canopen  library flexarm_sim_canopen: flexarm-sim --transport canopen
#   flexarm_sim     executables flexarm-sim, flexarm-fixed
#   trace_replay    executable flexarm-trace-replay
#   bench           executables flexarm-bench, flexarm-step-count
include(${PROJECT_SOURCE_DIR}/cmake/Subdirs.cmake)
flexarm_add_subdirectories(simlib_canopen flexarm_sim trace_replay bench
  ADDED_ELSEWHERE simlib output_file)
