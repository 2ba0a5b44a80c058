# flexarm-ctl without a CAN bus: what happens before the interface is opened (scenario
# names, privileges after set-up). The runs themselves are HIL tests (tests/hil).
if(NOT TARGET flexarm-ctl)
  return()
endif()
add_executable(flexarm_ctl_cli_tests ctl_cli_test.cpp)
target_link_libraries(flexarm_ctl_cli_tests PRIVATE flexarm_test_common GTest::gtest_main flexarm_warnings)
target_compile_definitions(flexarm_ctl_cli_tests PRIVATE FLEXARM_CTL_EXE="$<TARGET_FILE:flexarm-ctl>")
add_dependencies(flexarm_ctl_cli_tests flexarm-ctl)
gtest_discover_tests(flexarm_ctl_cli_tests TEST_PREFIX "ctl_cli." PROPERTIES LABELS "cli")
