# Hardware-in-the-loop tests on a real vcan (label "hil"): each add_test boots one
# user-mode-linux guest through tools/with-vcan (or uses the host's vcan when it has one).
# See docs/vcan.md. Needs: user-mode-linux kmod can-utils iproute2 tshark (dumpcap).
if(NOT TARGET flexarm_socketcan)
  return()
endif()

set(_with_vcan ${CMAKE_SOURCE_DIR}/tools/with-vcan)
set(_hil_out ${CMAKE_CURRENT_BINARY_DIR}/out)
file(MAKE_DIRECTORY ${_hil_out})

# Error messages of open(): no vcan needed, runs on the host.
add_executable(flexarm_socketcan_open_errors_test socketcan_open_errors_test.cpp)
target_link_libraries(flexarm_socketcan_open_errors_test PRIVATE flexarm_socketcan
  flexarm_warnings GTest::gtest_main)
add_test(NAME unit.socketcan_open_errors COMMAND flexarm_socketcan_open_errors_test)
set_tests_properties(unit.socketcan_open_errors PROPERTIES LABELS "unit;can_bridge")

# Everything that needs vcan, in one binary = one guest boot per configuration.
add_executable(flexarm_hil_socketcan socketcan_hil_test.cpp)
target_link_libraries(flexarm_hil_socketcan PRIVATE flexarm_socketcan flexarm_warnings
  GTest::gtest_main)

# Classical CAN interface (mtu 16); also captures one CANopen cycle for tshark.
add_test(NAME hil.socketcan
  COMMAND ${_with_vcan} --timeout 600 -- $<TARGET_FILE:flexarm_hil_socketcan>
          --gtest_output=xml:${_hil_out}/socketcan.xml)
set_tests_properties(hil.socketcan PROPERTIES LABELS "hil" TIMEOUT 660
  ENVIRONMENT "FLEXARM_HIL_OUT_DIR=${_hil_out};FLEXARM_HIL_PCAP=${_hil_out}/canopen_cycle.pcapng"
  FIXTURES_SETUP hil_canopen_capture)

# CAN FD interface (mtu 72): the same checks with FD frames added.
add_test(NAME hil.socketcan_fd
  COMMAND ${_with_vcan} --fd --timeout 600 -- $<TARGET_FILE:flexarm_hil_socketcan>
          --gtest_filter=-Hil.CanopenControlCycleCapture
          --gtest_output=xml:${_hil_out}/socketcan_fd.xml)
set_tests_properties(hil.socketcan_fd PROPERTIES LABELS "hil" TIMEOUT 660
  ENVIRONMENT "FLEXARM_HIL_OUT_DIR=${_hil_out};FLEXARM_HIL_FLOOD_FRAMES=10000")

# Decode the capture on the host: tshark -d can.subdissector,canopen.
add_test(NAME hil.canopen_tshark_decode
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/decode_canopen.sh ${_hil_out}/canopen_cycle.pcapng)
set_tests_properties(hil.canopen_tshark_decode PROPERTIES LABELS "hil"
  FIXTURES_REQUIRED hil_canopen_capture TIMEOUT 120)

# with-vcan itself: exit status, stdout/stderr separation, env, cwd, timeout, the
# netns/host paths (inside a guest whose kernel has vcan).
add_test(NAME hil.with_vcan_tool
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/with_vcan_selftest.sh ${_with_vcan})
set_tests_properties(hil.with_vcan_tool PROPERTIES LABELS "hil" TIMEOUT 300)
include(${CMAKE_CURRENT_SOURCE_DIR}/plant_smoke.cmake)  # flexarm-plant smoke test
include(${CMAKE_CURRENT_SOURCE_DIR}/ctl_plant.cmake)  # flexarm-ctl vs flexarm-plant (docs/hil.md)
include(${CMAKE_CURRENT_SOURCE_DIR}/faults.cmake)  # fault injection on vcan (docs/hil.md)
include(${CMAKE_CURRENT_SOURCE_DIR}/ctl_sim_compare.cmake)  # HIL vs flexarm-sim --transport canopen (docs/hil.md)
include(${CMAKE_CURRENT_SOURCE_DIR}/realtime.cmake)  # system-call budget, real time, jitter benchmark (docs/hil.md)
