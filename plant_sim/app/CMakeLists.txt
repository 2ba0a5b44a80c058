# flexarm-plant: the emulated arm (drives 1-3, gauge 4, MuJoCo plant) on a SocketCAN
# interface. docs/hil.md "Plant side".
add_executable(flexarm-plant main.cpp)
target_link_libraries(flexarm-plant PRIVATE flexarm_plant_nodes flexarm_socketcan
  CLI11::CLI11 flexarm_warnings)
