# Real time and timing on vcan (docs/hil.md "System-call budget", "Real time", "Timing").
# Included from CMakeLists.txt.
if(TARGET flexarm-ctl AND TARGET flexarm-plant)
  # strace counts per cycle, lock-step fig7-com shortened: flexarm-ctl <= 6, flexarm-plant <= 4.
  add_test(NAME hil.syscall_budget
    COMMAND ${_with_vcan} --timeout 900 -- ${CMAKE_CURRENT_SOURCE_DIR}/syscall_budget.sh
            $<TARGET_FILE:flexarm-ctl> $<TARGET_FILE:flexarm-plant> ${_hil_out}/syscall_budget)
  set_tests_properties(hil.syscall_budget PROPERTIES LABELS "hil" TIMEOUT 960)
  # Both programs in real time, fig7-com shortened: counts and the safe end, never wall time.
  add_test(NAME hil.ctl_plant_fig7_realtime
    COMMAND ${_with_vcan} --timeout 600 -- ${CMAKE_CURRENT_SOURCE_DIR}/ctl_plant_realtime.sh
            $<TARGET_FILE:flexarm-ctl> $<TARGET_FILE:flexarm-plant> ${_hil_out}/ctl_fig7_realtime)
  set_tests_properties(hil.ctl_plant_fig7_realtime PROPERTIES LABELS "hil" TIMEOUT 660)
  # tools/jitter.sh runs (it boots its own guest) and its JSON has every field.
  add_test(NAME hil.jitter_tool
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/jitter_tool.sh ${CMAKE_SOURCE_DIR} ${_hil_out}/jitter)
  set_tests_properties(hil.jitter_tool PROPERTIES LABELS "hil" TIMEOUT 900
    ENVIRONMENT "FLEXARM_BUILD_DIR=${CMAKE_BINARY_DIR}")
endif()
