# CAN protocol layer unit tests: codecs vs hand-written golden frames, SDO, CiA 402,
# monitors on the injected clock, malformed input, device files (EDS/DBC) vs code tables.
add_executable(flexarm_hal_tests
  codec_test.cpp
  sdo_test.cpp
  cia402_test.cpp
  monitor_test.cpp
  master_test.cpp
  budget_test.cpp
  device_files_test.cpp
  random_frames_test.cpp
  transmit_test.cpp
  master_receive_test.cpp)
target_link_libraries(flexarm_hal_tests PRIVATE flexarm_hal flexarm_canopen_slave GTest::gtest_main flexarm_warnings)
target_compile_definitions(flexarm_hal_tests PRIVATE
  FLEXARM_PROTOCOL_DIR="${PROJECT_SOURCE_DIR}/can_bridge/protocol")
gtest_discover_tests(flexarm_hal_tests TEST_PREFIX "hal." DISCOVERY_TIMEOUT 60)
