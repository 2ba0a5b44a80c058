# flexarm-plant's command line: bad flags exit 2 with a message naming the flag, before
# any interface is opened (no vcan needed).
if(NOT TARGET flexarm-plant)
  return()
endif()
add_executable(flexarm_plant_cli_tests plant_cli_test.cpp)
target_link_libraries(flexarm_plant_cli_tests PRIVATE flexarm_test_common GTest::gtest_main flexarm_warnings)
target_compile_definitions(flexarm_plant_cli_tests PRIVATE FLEXARM_PLANT_EXE="$<TARGET_FILE:flexarm-plant>")
add_dependencies(flexarm_plant_cli_tests flexarm-plant)
gtest_discover_tests(flexarm_plant_cli_tests TEST_PREFIX "plant_cli." PROPERTIES LABELS "cli")
