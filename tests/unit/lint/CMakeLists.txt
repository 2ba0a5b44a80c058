# Static analysis as CTests (label lint): cppcheck, clang-tidy, embedded grep rules.
# The translation-unit list is explicit (tools/lint/lint-files.sh) so a source file added
# elsewhere is not analysed until it is added there on purpose. The checks do not depend
# on the build flags, so they run once, in the unsanitised tree (release): a tree built
# with -fsanitize (preset asan) does not register them.
#   ctest --preset release -L lint --output-on-failure

# One TU including every firmware/hal header under lint, compiled with the embedded
# dialect and the project warnings (so each header is also checked to compile in the
# embedded dialect); clang-tidy and cppcheck analyse it through compile_commands.json.
add_library(flexarm_lint_headers OBJECT all_headers.cpp)
target_link_libraries(flexarm_lint_headers PRIVATE flexarm_firmware flexarm_canopen_slave flexarm_embedded flexarm_warnings)

if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  return()
endif()

set(_lint ${PROJECT_SOURCE_DIR}/tools/lint)

add_test(NAME lint.embedded_rules COMMAND bash ${_lint}/embedded-rules.sh)
add_test(NAME lint.embedded_rules_selftest COMMAND bash ${_lint}/embedded-rules.sh --self-test)
set_tests_properties(lint.embedded_rules lint.embedded_rules_selftest PROPERTIES
  LABELS lint TIMEOUT 120)
# The code style: every first-party C++ file as .clang-format formats it (skipped, exit 77,
# without clang-format).
add_test(NAME lint.clang_format COMMAND bash ${_lint}/clang-format-check.sh)
set_tests_properties(lint.clang_format PROPERTIES LABELS lint SKIP_RETURN_CODE 77 TIMEOUT 300)

find_program(FLEXARM_CPPCHECK cppcheck)
find_program(FLEXARM_CLANG_TIDY NAMES clang-tidy-14 clang-tidy)
# Without the tool the test is skipped (exit 77), not silently absent: tools/setup.sh
# installs both.
foreach(_t IN ITEMS cppcheck clang-tidy)
  string(REPLACE "-" "_" _name ${_t})
  string(TOUPPER "FLEXARM_${_name}" _var)
  if(${_var})
    add_test(NAME lint.${_name} COMMAND bash ${_lint}/${_t}.sh ${CMAKE_BINARY_DIR})
  else()
    add_test(NAME lint.${_name} COMMAND sh -c "echo '${_t} not installed (tools/setup.sh)'; exit 77")
  endif()
  set_tests_properties(lint.${_name} PROPERTIES LABELS lint SKIP_RETURN_CODE 77 TIMEOUT 600)
endforeach()
# clang-tidy parses every TU like a compiler: give it both cores to itself.
set_tests_properties(lint.clang_tidy PROPERTIES PROCESSORS 2)
# clang-tidy's host profile on every other first-party TU (can_bridge, plant_sim, tools,
# tests: about 70): label lint_all, not lint, so that the CI's lint stage stays at the
# embedded set; run it on its own (ctest -L lint_all), the pre-commit hook checks the
# changed files in their profile (docs/architecture.md "Static analysis").
if(FLEXARM_CLANG_TIDY)
  add_test(NAME lint.clang_tidy_host COMMAND bash ${_lint}/clang-tidy.sh ${CMAKE_BINARY_DIR} host)
  set_tests_properties(lint.clang_tidy_host PROPERTIES LABELS lint_all PROCESSORS 2 TIMEOUT 7200)
endif()

# Doxygen: the /// comments of the public headers build without a warning
# (cmake/Doxygen.cmake: WARN_AS_ERROR = FAIL_ON_WARNINGS). Skipped (77) without doxygen.
if(TARGET flexarm_doxygen)
  add_test(NAME lint.doxygen COMMAND ${DOXYGEN_EXECUTABLE} ${CMAKE_BINARY_DIR}/Doxyfile.flexarm_doxygen
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
else()
  add_test(NAME lint.doxygen COMMAND sh -c "echo 'doxygen not installed (tools/setup.sh)'; exit 77")
endif()
set_tests_properties(lint.doxygen PROPERTIES LABELS lint SKIP_RETURN_CODE 77 TIMEOUT 300)
