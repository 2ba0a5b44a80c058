# flexarm-sim: offline closed-loop simulator (host, Linux). Controller (firmware
# control_law.hpp, double) and plant in one process, deterministic, faster than real time.
#   flexarm_simlib : scenario/config loading, plant adapters, transport model, run loop,
#                    recorders, sweep (used by the executable and by tests)
#   flexarm-sim    : thin command-line front end (CLI11)
# See docs/simulator.md.
find_package(Threads REQUIRED)

# flexarm_output_file: output files written under a temporary name and renamed when
# complete, never through a symbolic link (also used by flexarm_plant_nodes' truth log and
# flexarm-ctl; output_file.hpp).
add_library(flexarm_output_file STATIC src/output_file.cpp)
target_include_directories(flexarm_output_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flexarm_output_file PRIVATE flexarm_warnings)

add_library(flexarm_simlib STATIC
  src/config.cpp
  src/model_plant.cpp
  src/plant.cpp
  src/transport.cpp
  src/run.cpp
  src/metrics.cpp
  src/recorder.cpp
  src/replay.cpp
  src/sweep.cpp)
target_include_directories(flexarm_simlib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flexarm_simlib
  PUBLIC flexarm_firmware flexarm_output_file Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE tomlplusplus::tomlplusplus flexarm_warnings)
target_compile_definitions(flexarm_simlib PUBLIC
  FLEXARM_SIM_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios"
  FLEXARM_SIM_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/../plot_run.py")

# The MuJoCo plant (plant_sim/, target flexarm_plant) is used when it exists; without it
# only the rigid-model plant is available (see src/plant.cpp).
if(TARGET flexarm_plant)
  target_sources(flexarm_simlib PRIVATE src/mujoco_adapter.cpp)
  target_link_libraries(flexarm_simlib PRIVATE flexarm_plant)
  target_compile_definitions(flexarm_simlib PRIVATE FLEXARM_SIM_HAVE_MUJOCO=1)
else()
  message(STATUS "flexarm-sim: target flexarm_plant not found; only --plant model is available")
endif()

# flexarm-fixed: the fixed-point range table and open-loop accuracy (docs/fixed-point.md).
add_executable(flexarm-fixed src/fixed_main.cpp)
target_link_libraries(flexarm-fixed PRIVATE flexarm_simlib flexarm_warnings)

add_executable(flexarm-sim src/main.cpp)
target_link_libraries(flexarm-sim PRIVATE flexarm_simlib CLI11::CLI11 flexarm_warnings)

# flexarm_sim_canopen: --transport canopen, the CANopen controller loop of flexarm-ctl
# (flexarm_ctl_loop, can_bridge/ctl) against the emulated nodes (flexarm_plant_nodes) in
# one process. A separate library: flexarm_ctl_loop links flexarm_simlib.
if(TARGET flexarm_ctl_loop AND TARGET flexarm_plant_nodes)
  add_library(flexarm_sim_canopen STATIC src/canopen_run.cpp)
  target_link_libraries(flexarm_sim_canopen PUBLIC flexarm_simlib PRIVATE flexarm_ctl_loop flexarm_plant_nodes
    flexarm_warnings)
  target_link_libraries(flexarm-sim PRIVATE flexarm_sim_canopen)
  target_compile_definitions(flexarm-sim PRIVATE FLEXARM_SIM_HAVE_CANOPEN=1)
else()
  message(STATUS "flexarm-sim: flexarm_ctl_loop or flexarm_plant_nodes missing; no --transport canopen")
endif()
