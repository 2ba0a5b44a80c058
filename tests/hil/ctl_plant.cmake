# flexarm-ctl (controller side) against flexarm-plant (plant side) on one vcan0, lock-step,
# the Fig. 7 scenario (momentum conservation) with a 1 s hold. Included from CMakeLists.txt.
if(TARGET flexarm-ctl AND TARGET flexarm-plant)
  add_test(NAME hil.ctl_plant_fig7_lockstep
    COMMAND ${_with_vcan} --timeout 600 -- ${CMAKE_CURRENT_SOURCE_DIR}/ctl_plant_lockstep.sh
            $<TARGET_FILE:flexarm-ctl> $<TARGET_FILE:flexarm-plant> ${_hil_out}/ctl_fig7 fig7
            --set scenario.hold_s=1)
  set_tests_properties(hil.ctl_plant_fig7_lockstep PROPERTIES LABELS "hil" TIMEOUT 660)
endif()
