# Fault injection on vcan0 (docs/hil.md "Fault tests on vcan"): flexarm-ctl lock-step
# against flexarm-plant, several faults per guest boot (each boot costs 4-10 s), run one
# after the other by fault_injection.sh, which reports each and fails if any fails.
# Included from CMakeLists.txt. Needs: user-mode-linux kmod can-utils iproute2.
if(TARGET flexarm-ctl AND TARGET flexarm-plant)
  # Node/process faults: plant frozen and killed (plant not answering), firmware killed
  # (drives: RPDO1 deadline -> EMCY 0x8250 + quick stop), stale gauge (flexarm-plant
  # --gauge-stall-after: "node 4: strain gauge data stale" after the 3 ms deadline).
  add_test(NAME hil.faults_nodes
    COMMAND ${_with_vcan} --timeout 400 -- ${CMAKE_CURRENT_SOURCE_DIR}/fault_injection.sh
            $<TARGET_FILE:flexarm-ctl> $<TARGET_FILE:flexarm-plant> ${_hil_out}/faults
            plant_stop plant_kill ctl_kill gauge_stale)
  # Bus faults: corrupt RPDO1 (drive EMCY 0x8210), corrupt feedback DLC (rejected),
  # cangen flood, interface down (last: it takes vcan0 down and up again).
  add_test(NAME hil.faults_bus
    COMMAND ${_with_vcan} --timeout 400 -- ${CMAKE_CURRENT_SOURCE_DIR}/fault_injection.sh
            $<TARGET_FILE:flexarm-ctl> $<TARGET_FILE:flexarm-plant> ${_hil_out}/faults
            corrupt_rpdo corrupt_dlc flood if_down)
  set_tests_properties(hil.faults_nodes hil.faults_bus PROPERTIES LABELS "hil" TIMEOUT 450)
endif()
