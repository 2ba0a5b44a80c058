# HIL vs simulation: the output of hil.ctl_plant_fig7_lockstep (flexarm-ctl vs flexarm-plant
# on vcan0, lock-step, Fig. 7, hold 1 s) against flexarm-sim --transport canopen with the same
# settings on the host: timeseries.csv and truth.csv byte-identical. docs/hil.md "HIL vs
# simulation". Included from CMakeLists.txt (after ctl_plant.cmake, whose fixture it needs).
if(TARGET flexarm-ctl AND TARGET flexarm-plant AND TARGET flexarm-sim AND TARGET flexarm_sim_canopen)
  add_test(NAME hil.ctl_sim_fig7_lockstep_compare
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ctl_sim_compare.sh ${_hil_out}/ctl_fig7
            $<TARGET_FILE:flexarm-sim> ${CMAKE_SOURCE_DIR}/tools/hil-compare.py ${_hil_out}/ctl_sim_fig7 fig7-com
            ${_ctl_fig7_args})
  set_tests_properties(hil.ctl_sim_fig7_lockstep_compare PROPERTIES LABELS "hil" TIMEOUT 300
    FIXTURES_REQUIRED hil_ctl_fig7)
endif()
