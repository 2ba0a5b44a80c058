# Benchmarks (docs/benchmarks.md), host only; off in the sanitiser preset (asan).
#   flexarm-bench       Google Benchmark (Debian libbenchmark-dev) timings
#   flexarm-step-count  N control steps, for callgrind instruction counts (tools/bench.sh)
# No timing is asserted: the only CTest, bench.smoke, checks that every benchmark runs.
if(NOT FLEXARM_BUILD_BENCHMARKS)
  return()
endif()
find_package(benchmark REQUIRED)

add_executable(flexarm-bench bench_main.cpp)
target_link_libraries(flexarm-bench PRIVATE flexarm_firmware flexarm_hal flexarm_canopen_slave benchmark::benchmark flexarm_warnings)

add_executable(flexarm-step-count step_count.cpp)
target_link_libraries(flexarm-step-count PRIVATE flexarm_firmware flexarm_warnings)

# Smoke tests (label bench). tools/ is configured before the top-level enable_testing()
# (CMakeLists.txt), so an add_test() here would be dropped: the registration is deferred
# to the end of the top-level directory, where testing is enabled.
function(_flexarm_bench_smoke_tests)
  if(NOT FLEXARM_BUILD_TESTS)
    return()
  endif()
  # Google Benchmark 1.7: --benchmark_min_time takes seconds as a plain number.
  add_test(NAME bench.smoke COMMAND flexarm-bench --benchmark_min_time=0.001)
  add_test(NAME bench.step_count_smoke COMMAND flexarm-step-count double inside 10)
  set_tests_properties(bench.smoke bench.step_count_smoke PROPERTIES
    LABELS bench TIMEOUT 120
    # a benchmark that reports an error (SkipWithError) must fail the smoke test
    FAIL_REGULAR_EXPRESSION "ERROR OCCURRED")
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL _flexarm_bench_smoke_tests)
