# Emulated CAN nodes and EmulatedBus (plant_sim/nodes) over MemoryCanPort, explicit time.
add_executable(flexarm_nodes_tests nodes_test.cpp)
target_link_libraries(flexarm_nodes_tests PRIVATE flexarm_plant_nodes GTest::gtest_main
  flexarm_warnings)
gtest_discover_tests(flexarm_nodes_tests TEST_PREFIX "nodes." DISCOVERY_TIMEOUT 60)
