# The firmware cycle on a recorded HIL bus trace (docs/cross.md "The whole cycle on two boards"). Label: target.
#   ctest -L target --output-on-failure
set(_trace_tools ${PROJECT_SOURCE_DIR}/tools/trace)
set(_fig7_log ${CMAKE_CURRENT_SOURCE_DIR}/data/fig7-hil-lockstep.candump.log.xz)
set(_target_out ${CMAKE_CURRENT_BINARY_DIR}/out)

# Host replay, S = double, reproduces every frame flexarm-ctl sent in the HIL run.
add_test(NAME target.host_replay_double
         COMMAND ${_trace_tools}/host-replay-test.sh $<TARGET_FILE:flexarm-trace-replay> ${_fig7_log}
                 ${_target_out}/host)
set_tests_properties(target.host_replay_double PROPERTIES
  LABELS target TIMEOUT 300 FIXTURES_SETUP flexarm_target_host_replay)

# Board images (presets mps2-an386, ...): build, run under QEMU (-icount shift=0), compare
# with the host replay of the same scalar cycle by cycle; OUT/<board>/target-report.json.
set(_cross_tools ${PROJECT_SOURCE_DIR}/tools/cross)
foreach(_b IN ITEMS "mps2-an386|an386|float" "mps2-an385|an385|fixed")
  string(REPLACE "|" ";" _b ${_b})
  list(GET _b 0 _board)
  list(GET _b 1 _short)
  list(GET _b 2 _scalar)
  set(_dir ${CMAKE_BINARY_DIR}/${_board})
  set(_elf ${_dir}/firmware/board/cortex_m4f/flexarm_target_${_short}.elf)
  add_test(NAME target.${_short}_build
           COMMAND ${_cross_tools}/build-board.sh ${_board} ${_dir} flexarm_target_${_short}.elf)
  set_tests_properties(target.${_short}_build PROPERTIES
    LABELS target TIMEOUT 1800 SKIP_RETURN_CODE 77 FIXTURES_SETUP flexarm_target_${_short}
    RESOURCE_LOCK flexarm_target_${_short}_tree)
  add_test(NAME target.${_short}_${_scalar}_replay
           COMMAND ${_trace_tools}/target-test.sh ${_board} ${_scalar} ${_elf} ${_target_out}/host
                   ${_target_out}/${_board})
  set_tests_properties(target.${_short}_${_scalar}_replay PROPERTIES
    LABELS target TIMEOUT 900 SKIP_RETURN_CODE 77
    FIXTURES_REQUIRED "flexarm_target_${_short};flexarm_target_host_replay")
endforeach()

# No floating point in the Cortex-M3 image, as a link error (tools/cross/float-link-test.sh,
# probes in firmware/board/cortex_m4f/float_probes/), in the mps2-an385 tree.
set(_an385_dir ${CMAKE_BINARY_DIR}/mps2-an385)
foreach(_p IN ITEMS "none|link|float_probe_control" "float|fail|float_link_error_float"
                    "double|fail|float_link_error_double" "libm|fail|float_link_error_libm")
  string(REPLACE "|" ";" _p ${_p})
  list(GET _p 0 _probe)
  list(GET _p 1 _expect)
  list(GET _p 2 _name)
  add_test(NAME target.${_name} COMMAND ${_cross_tools}/float-link-test.sh ${_an385_dir} ${_probe} ${_expect})
  set_tests_properties(target.${_name} PROPERTIES
    LABELS target TIMEOUT 600 SKIP_RETURN_CODE 77 FIXTURES_REQUIRED flexarm_target_an385
    RESOURCE_LOCK flexarm_target_an385_tree)
endforeach()
