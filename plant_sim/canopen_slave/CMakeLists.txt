# flexarm_canopen_slave: the slave side of CANopen, used only by the emulated nodes
# (plant_sim/nodes) and tests: the drive's and the gauge's object dictionaries (the
# tables the EDS files are checked against) and the SDO server over them. Heap-free and
# OS-free like hal/ (built with the embedded dialect, under the embedded clang-tidy
# profile), but not part of the firmware: the master (hal::canopen::Master) has only the
# SDO client (hal/sdo.hpp). docs/can-protocol.md "Object dictionaries".
add_library(flexarm_canopen_slave STATIC
  src/object_dictionary.cpp
  src/sdo_server.cpp)
target_include_directories(flexarm_canopen_slave PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flexarm_canopen_slave PUBLIC flexarm_hal PRIVATE flexarm_embedded flexarm_warnings)
