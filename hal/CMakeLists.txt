# Hardware abstraction: interfaces (CAN port, clock, drives, strain gauge) and the
# heap-free CANopen codecs. OS-free; runs on the target board too.
add_library(flexarm_hal INTERFACE)
target_include_directories(flexarm_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
