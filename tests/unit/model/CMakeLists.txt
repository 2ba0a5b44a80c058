# Model and control-law unit tests (pure firmware code, no plant, no I/O).
add_executable(flexarm_model_tests model_test.cpp control_law_test.cpp fold_plan_test.cpp trajectory_test.cpp float_trig_test.cpp)
target_include_directories(flexarm_model_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(flexarm_model_tests PRIVATE flexarm_firmware GTest::gtest_main flexarm_warnings)
gtest_discover_tests(flexarm_model_tests DISCOVERY_TIMEOUT 60)

# The control step allocates nothing: global operator new / malloc are replaced by
# counting versions in this binary only.
add_executable(flexarm_noalloc_test noalloc_test.cpp)
target_link_libraries(flexarm_noalloc_test PRIVATE flexarm_firmware flexarm_warnings)
add_test(NAME noalloc.control_step COMMAND flexarm_noalloc_test)
