# Emulated CAN nodes and EmulatedBus (plant_sim/nodes) over MemoryCanPort, explicit time.
add_executable(flexarm_nodes_tests nodes_test.cpp)
target_link_libraries(flexarm_nodes_tests PRIVATE flexarm_plant_nodes GTest::gtest_main
  flexarm_warnings)
gtest_discover_tests(flexarm_nodes_tests TEST_PREFIX "nodes." DISCOVERY_TIMEOUT 60)

# The EDS files read over SDO from the emulated nodes by a test-side master (no hal codec).
add_executable(flexarm_eds_sdo_tests eds_sdo_test.cpp)
target_link_libraries(flexarm_eds_sdo_tests PRIVATE flexarm_plant_nodes GTest::gtest_main
  flexarm_warnings)
target_compile_definitions(flexarm_eds_sdo_tests PRIVATE
  FLEXARM_PROTOCOL_DIR="${PROJECT_SOURCE_DIR}/can_bridge/protocol")
gtest_discover_tests(flexarm_eds_sdo_tests TEST_PREFIX "nodes." DISCOVERY_TIMEOUT 60)
