# Helpers shared by the test executables (header only): run_command.hpp for the
# command-line tests of flexarm-sim, flexarm-ctl and flexarm-plant.
add_library(flexarm_test_common INTERFACE)
target_include_directories(flexarm_test_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
