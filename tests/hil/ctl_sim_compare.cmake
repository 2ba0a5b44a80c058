# HIL vs simulation: flexarm-ctl vs flexarm-plant on vcan0 (lock-step, Fig. 7, hold 1 s),
# then flexarm-sim --transport canopen with the same settings, compared sample by sample by
# tools/hil-compare.py (max |d base deflection| <= 1e-9 m). docs/hil.md "HIL vs simulation".
# Included from CMakeLists.txt.
if(TARGET flexarm-ctl AND TARGET flexarm-plant AND TARGET flexarm-sim AND TARGET flexarm_sim_canopen)
  add_test(NAME hil.ctl_sim_fig7_lockstep_compare
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/ctl_sim_compare.sh ${_with_vcan}
            $<TARGET_FILE:flexarm-ctl> $<TARGET_FILE:flexarm-plant> $<TARGET_FILE:flexarm-sim>
            ${CMAKE_SOURCE_DIR}/tools/hil-compare.py ${_hil_out}/ctl_sim_fig7 fig7
            --set scenario.hold_s=1)
  set_tests_properties(hil.ctl_sim_fig7_lockstep_compare PROPERTIES LABELS "hil" TIMEOUT 720)
endif()
