# flexarm-ctl (controller side) against flexarm-plant (plant side) on one vcan0, lock-step,
# the Fig. 7 scenario (momentum conservation) with a 1 s hold. Its output is compared with
# flexarm-sim by hil.ctl_sim_fig7_lockstep_compare (ctl_sim_compare.cmake, fixture
# hil_ctl_fig7). Included from CMakeLists.txt.
set(_ctl_fig7_args --set scenario.hold_s=1)
if(TARGET flexarm-ctl AND TARGET flexarm-plant)
  add_test(NAME hil.ctl_plant_fig7_lockstep
    COMMAND ${_with_vcan} --timeout 900 -- ${CMAKE_CURRENT_SOURCE_DIR}/ctl_plant_lockstep.sh
            $<TARGET_FILE:flexarm-ctl> $<TARGET_FILE:flexarm-plant> ${_hil_out}/ctl_fig7 fig7-com
            ${_ctl_fig7_args})
  set_tests_properties(hil.ctl_plant_fig7_lockstep PROPERTIES LABELS "hil" TIMEOUT 960
    FIXTURES_SETUP hil_ctl_fig7)
endif()
