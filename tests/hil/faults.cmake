# Fault injection on vcan0 (docs/hil.md "Fault tests on vcan"): flexarm-ctl lock-step
# against flexarm-plant, several faults per guest boot, run one after the other by
# fault_injection.sh, which reports each and fails if any fails. Three CTests of similar
# length (each boots one qemu guest), so that ctest -j2 runs them side by side; each has its
# own output directory (fault_injection.sh clears its cases and its reference there).
# Included from CMakeLists.txt. Needs: qemu-system-x86 (or user-mode-linux), can-utils,
# iproute2.
if(TARGET flexarm-ctl AND TARGET flexarm-plant AND TARGET flexarm-sim)
  set(_faults_cmd ${CMAKE_CURRENT_SOURCE_DIR}/fault_injection.sh $<TARGET_FILE:flexarm-ctl>
      $<TARGET_FILE:flexarm-plant> $<TARGET_FILE:flexarm-sim>)
  # Dead or silent nodes: plant frozen / killed (also beside unrelated traffic), firmware
  # killed (drives: dead master -> EMCY 0x8250, quick stop), stale gauge, a second plant.
  add_test(NAME hil.faults_nodes
    COMMAND ${_with_vcan} --timeout 900 -- ${_faults_cmd} ${_hil_out}/faults_nodes
            plant_stop plant_kill plant_kill_traffic ctl_kill gauge_stale second_plant)
  # Another master and the link: corrupt RPDO1 (EMCY 0x8210), foreign NMT (reset node 1,
  # stop node 2), foreign SYNC, interface bounced, down for 50 ms, down (last).
  add_test(NAME hil.faults_bus
    COMMAND ${_with_vcan} --timeout 900 -- ${_faults_cmd} ${_hil_out}/faults_bus
            corrupt_rpdo nmt_reset nmt_stop foreign_sync if_bounce if_down_50ms if_down)
  # Complete runs compared with the flexarm-sim reference: corrupt feedback DLC
  # (rejected), flood of one unused id (filtered), random flood (same result or a fault).
  add_test(NAME hil.faults_traffic
    COMMAND ${_with_vcan} --timeout 900 -- ${_faults_cmd} ${_hil_out}/faults_traffic
            corrupt_dlc flood_one_id flood)
  set_tests_properties(hil.faults_nodes hil.faults_bus hil.faults_traffic
    PROPERTIES LABELS "hil" TIMEOUT 960)
endif()
