# Unit tests of flexarm-sim (tools/flexarm_sim): configuration errors and overrides,
# transport model, determinism, summary fields, CLI exit status, --transport canopen.
if(NOT TARGET flexarm_simlib)
  return()
endif()
add_executable(flexarm_sim_tests
  config_test.cpp
  transport_test.cpp
  run_test.cpp
  cli_test.cpp
  output_file_test.cpp
  montecarlo_test.cpp
  period_test.cpp)
if(TARGET flexarm_sim_canopen)
  target_sources(flexarm_sim_tests PRIVATE canopen_test.cpp safe_state_test.cpp)
  target_link_libraries(flexarm_sim_tests PRIVATE flexarm_sim_canopen flexarm_ctl_loop flexarm_plant_nodes)
  target_compile_definitions(flexarm_sim_tests PRIVATE FLEXARM_TEST_HAVE_CANOPEN=1)
endif()
target_link_libraries(flexarm_sim_tests PRIVATE flexarm_test_common flexarm_simlib GTest::gtest_main flexarm_warnings)
target_compile_definitions(flexarm_sim_tests PRIVATE FLEXARM_SIM_EXE="$<TARGET_FILE:flexarm-sim>")
add_dependencies(flexarm_sim_tests flexarm-sim)
gtest_discover_tests(flexarm_sim_tests PROPERTIES LABELS "sim")
