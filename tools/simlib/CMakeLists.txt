# flexarm_simlib: the host simulation library shared by flexarm-sim, flexarm-ctl and
# flexarm-plant: scenario and configuration loading (TOML), the plant adapters (rigid model;
# MuJoCo when plant_sim/ is built), the transport model, the closed-loop run loop, metrics,
# recorders (CSV, summary.json), replay and sweep. A library folder: it depends on
# firmware/ (and plant_sim/'s flexarm_plant for the MuJoCo adapter), never on an
# executable's folder. Front ends: tools/flexarm_sim (flexarm-sim, flexarm-fixed).
# See docs/simulator.md and docs/architecture.md.
find_package(Threads REQUIRED)

add_library(flexarm_simlib STATIC
  src/config.cpp
  src/model_plant.cpp
  src/plant.cpp
  src/transport.cpp
  src/run.cpp
  src/metrics.cpp
  src/recorder.cpp
  src/replay.cpp
  src/sweep.cpp
  src/fold_planner.cpp
  src/montecarlo.cpp)
target_include_directories(flexarm_simlib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flexarm_simlib
  PUBLIC flexarm_firmware flexarm_output_file Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE tomlplusplus::tomlplusplus flexarm_warnings)
target_compile_definitions(flexarm_simlib PUBLIC
  FLEXARM_SIM_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenarios"
  FLEXARM_SIM_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/tools/plot_run.py")

# The MuJoCo plant (plant_sim/, target flexarm_plant) is used when it exists; without it
# only the rigid-model plant is available (see src/plant.cpp).
if(TARGET flexarm_plant)
  target_sources(flexarm_simlib PRIVATE src/mujoco_adapter.cpp)
  target_link_libraries(flexarm_simlib PRIVATE flexarm_plant)
  target_compile_definitions(flexarm_simlib PRIVATE FLEXARM_SIM_HAVE_MUJOCO=1)
else()
  message(STATUS "flexarm_simlib: target flexarm_plant not found; only --plant model is available")
endif()
