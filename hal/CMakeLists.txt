# Hardware abstraction: interfaces (CAN port, clock, drives, strain gauge) and the
# heap-free CANopen codecs (docs/can-protocol.md). OS-free; runs on the target board too.
add_library(flexarm_hal STATIC
  src/canopen.cpp
  src/canopen_master.cpp
  src/cia402.cpp
  src/pdo.cpp
  src/sdo.cpp
  src/units.cpp)
target_include_directories(flexarm_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flexarm_hal PRIVATE flexarm_embedded flexarm_warnings)
