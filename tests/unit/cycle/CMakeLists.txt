# The firmware cycle, start-up sequencer, faults and base-state estimator on an in-memory
# CAN port with an injected clock (docs/hil.md). Nothing is timed by the wall clock.
add_executable(flexarm_cycle_tests
  cycle_test.cpp
  cycle_bus_test.cpp
  startup_test.cpp
  fault_test.cpp
  monitor_quiet_test.cpp
  lockstep_test.cpp
  controller_loop_test.cpp
  estimator_test.cpp
  raw_units_test.cpp)
target_link_libraries(flexarm_cycle_tests PRIVATE flexarm_firmware flexarm_simlib
  GTest::gtest_main flexarm_warnings)
gtest_discover_tests(flexarm_cycle_tests TEST_PREFIX "cycle." DISCOVERY_TIMEOUT 60)
