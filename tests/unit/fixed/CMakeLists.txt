# fx::Fixed (firmware/include/flexarm/fw/fixed.hpp) and the fixed-point controller.
add_executable(flexarm_fixed_tests fixed_test.cpp fixed_reference_test.cpp)
target_link_libraries(flexarm_fixed_tests PRIVATE flexarm_firmware GTest::gtest_main flexarm_warnings)
gtest_discover_tests(flexarm_fixed_tests DISCOVERY_TIMEOUT 60)

# Mistakes that must not compile: a product of a 64-bit intermediate (no 128-bit
# arithmetic on the target) and an implicit conversion between two formats.
get_target_property(_fx_inc flexarm_firmware INTERFACE_INCLUDE_DIRECTORIES)
foreach(_case int64_product format_mismatch)
  add_test(NAME fixed.compile_fails.${_case}
    COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only -DFLEXARM_CASE_${_case}
            -I${CMAKE_SOURCE_DIR}/firmware/include ${CMAKE_CURRENT_SOURCE_DIR}/compile_fail.cpp)
  set_tests_properties(fixed.compile_fails.${_case} PROPERTIES WILL_FAIL TRUE)
endforeach()
add_test(NAME fixed.compile_fails.control
  COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only
          -I${CMAKE_SOURCE_DIR}/firmware/include ${CMAKE_CURRENT_SOURCE_DIR}/compile_fail.cpp)

# The fixed-point controller against double: range headroom over the sizing runs,
# open-loop accuracy, closed loop (ideal and in-process CANopen), determinism, overflow.
if(TARGET flexarm_simlib AND TARGET flexarm_sim_canopen)
  add_executable(flexarm_fixed_law_tests fixed_law_test.cpp)
  target_link_libraries(flexarm_fixed_law_tests PRIVATE flexarm_sim_canopen flexarm_simlib GTest::gtest_main flexarm_warnings)
  gtest_discover_tests(flexarm_fixed_law_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "fixed" TIMEOUT 600)
endif()
