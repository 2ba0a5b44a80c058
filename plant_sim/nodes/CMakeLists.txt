# flexarm_plant_nodes: the emulated CANopen nodes (three CiA 402 drives, the strain gauge)
# and EmulatedBus (nodes + MujocoPlant, lock-step / real-time). Talks through hal::CanPort
# only, time by argument only. See docs/hil.md "Plant side".
add_library(flexarm_plant_nodes STATIC
  src/emulated_nodes.cpp
  src/emulated_bus.cpp
  src/sensor_model.cpp)
target_include_directories(flexarm_plant_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flexarm_plant_nodes
  PUBLIC flexarm_plant flexarm_canopen_slave flexarm_hal
  PRIVATE flexarm_output_file flexarm_warnings)
