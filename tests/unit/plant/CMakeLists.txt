# MuJoCo plant: MJCF vs the controller's hand-derived model, conservation laws, stepping.
add_executable(flexarm_plant_tests
  test_model_agreement.cpp
  test_plant_behaviour.cpp)
target_link_libraries(flexarm_plant_tests PRIVATE
  flexarm_plant flexarm_firmware GTest::gtest_main flexarm_warnings)
gtest_discover_tests(flexarm_plant_tests
  TEST_PREFIX "plant."
  DISCOVERY_TIMEOUT 30)
