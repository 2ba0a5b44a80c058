# The dependency direction is enforced (cmake/Layering.cmake): each probe configures the
# whole tree with one deliberate violation and must fail with the check's message; the
# clean configure must report 0 violations. Configure only (no build): a few seconds each.
set(_arch_common -G Ninja -DFLEXARM_BUILD_TESTS=OFF -DFLEXARM_BUILD_BENCHMARKS=OFF
  -DCMAKE_BUILD_TYPE=Release)
foreach(_probe upward executable include)
  add_test(NAME arch.layering_refuses_${_probe}
    COMMAND ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR} -B ${CMAKE_CURRENT_BINARY_DIR}/probe-${_probe}
      ${_arch_common} -DFLEXARM_LAYERING_PROBE=${_probe})
endforeach()
set_tests_properties(arch.layering_refuses_upward PROPERTIES
  PASS_REGULAR_EXPRESSION "flexarm_hal \\(hal, layer 0\\) links flexarm_firmware \\(firmware, layer 1\\)")
set_tests_properties(arch.layering_refuses_executable PROPERTIES
  PASS_REGULAR_EXPRESSION "flexarm_ctl_loop \\(can_bridge/ctl_loop\\) links the executable flexarm-sim")
set_tests_properties(arch.layering_refuses_include PROPERTIES
  PASS_REGULAR_EXPRESSION "flexarm_simlib includes [^\n]*tools/flexarm_sim/src, inside the executable folder tools/flexarm_sim")
add_test(NAME arch.layering_clean
  COMMAND ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR} -B ${CMAKE_CURRENT_BINARY_DIR}/probe-none ${_arch_common})
set_tests_properties(arch.layering_clean PROPERTIES
  PASS_REGULAR_EXPRESSION "layering: [0-9]+ targets checked, 0 violations")
set_tests_properties(arch.layering_refuses_upward arch.layering_refuses_executable
  arch.layering_refuses_include arch.layering_clean PROPERTIES LABELS "arch" RESOURCE_LOCK arch_configure)
