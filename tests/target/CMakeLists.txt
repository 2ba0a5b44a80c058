# The firmware cycle on a recorded HIL bus trace (docs/target-notes.md). Label: target.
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
