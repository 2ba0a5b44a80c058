# Project-wide warning set, applied per target with flexarm_warnings(<target>).
add_library(flexarm_warnings INTERFACE)
target_compile_options(flexarm_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Werror -Wshadow -Wconversion -Wno-sign-conversion
  -Wdouble-promotion -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wnull-dereference
  -Wformat=2)  # -Wformat-security and -Wformat-nonliteral: every printf format a literal
# Eigen headers are system headers (-isystem), so their internals do not trip -Werror.
