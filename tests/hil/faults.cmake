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
  # Dead or silent nodes: plant frozen / killed, firmware killed (drives: dead master ->
  # EMCY 0x8250, quick stop), stale gauge, a second plant answering as nodes 1-4.
  add_test(NAME hil.faults_nodes
    COMMAND ${_with_vcan} --timeout 900 -- ${_faults_cmd} ${_hil_out}/faults_nodes
            plant_stop plant_kill ctl_kill gauge_stale second_plant)
  # Corrupt RPDO1 (EMCY 0x8210), NMT from another master (reset node 1, stop node 2), the
  # link: bounced, down for 50 ms, down (last: it takes vcan0 down).
  add_test(NAME hil.faults_bus
    COMMAND ${_with_vcan} --timeout 900 -- ${_faults_cmd} ${_hil_out}/faults_bus
            corrupt_rpdo nmt_reset nmt_stop if_bounce if_down_50ms if_down)
  # Other traffic: corrupt feedback DLC (rejected), one unused id flooding (filtered),
  # random flood (the reference result or a clean fault) - complete runs compared with the
  # flexarm-sim reference -, SYNCs of another master, plant killed beside unrelated traffic.
  add_test(NAME hil.faults_traffic
    COMMAND ${_with_vcan} --timeout 900 -- ${_faults_cmd} ${_hil_out}/faults_traffic
            corrupt_dlc flood_one_id flood foreign_sync plant_kill_traffic)
  set_tests_properties(hil.faults_nodes hil.faults_bus hil.faults_traffic
    PROPERTIES LABELS "hil" TIMEOUT 960)
endif()
