# clang-tidy's host profile (tools/lint/clang-tidy.sh BUILD_DIR host; CTest
# lint.clang_tidy_host, label lint_all): every first-party translation unit outside the
# embedded set (can_bridge, plant_sim, tools, tests). The repository's .clang-tidy minus
# the embedded rules, which do not apply on a Linux host: the heap checks
# (cppcoreguidelines-no-malloc, hicpp-no-malloc: host code uses std::vector and
# std::string), cert-err58-cpp (static objects whose constructor may throw: CLI11 and
# GoogleTest registrations). Disabled with their reasons as in .clang-tidy, plus:
#   readability-convert-member-functions-to-static: fakes and test platforms implement an
#     interface or a concept by member functions; a static one would not model it.
#   readability-function-size / misc-no-recursion: test bodies and the TOML walker.
#   misc-non-private-member-variables-in-classes: GoogleTest fixtures hand their state to
#     the TEST_F bodies (subclasses) through protected members, and the fakes (fake_bus.hpp,
#     rig.hpp) expose what they recorded to the assertions; firmware/ and hal/ keep the
#     check (.clang-tidy, embedded profile).
Checks: >
  -*,
  bugprone-*,
  performance-*,
  portability-*,
  cppcoreguidelines-pro-type-cstyle-cast,
  misc-*,
  modernize-use-override,
  readability-*,
  -bugprone-easily-swappable-parameters,
  -readability-magic-numbers,
  -readability-identifier-length,
  -readability-braces-around-statements,
  -readability-uppercase-literal-suffix,
  -readability-function-cognitive-complexity,
  -readability-use-anyofallof,
  -bugprone-dynamic-static-initializers,
  -readability-convert-member-functions-to-static,
  -readability-function-size,
  -misc-no-recursion,
  -misc-non-private-member-variables-in-classes
WarningsAsErrors: '*'
# The project's own host headers (not Eigen, MuJoCo, CLI11, GoogleTest, nor /usr/include:
# the regex needs one of the project's folders; --system-headers is not given). A finding that
# clang-tidy places in a system header because its other half is in a project file (a
# redefinition of malloc with other parameter names) is fixed in the project file.
HeaderFilterRegex: '/(can_bridge|plant_sim|tools|tests)/(.*/)?(include/flexarm/|[a-z_]+\.hpp$)'
