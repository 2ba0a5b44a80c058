# libFuzzer targets: built only with clang (g++ is the default compiler and has no
# -fsanitize=fuzzer). Run: ./flexarm_hal_frame_fuzz -max_total_time=60
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_executable(flexarm_hal_frame_fuzz frame_decoders_fuzz.cpp)
  target_compile_options(flexarm_hal_frame_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(flexarm_hal_frame_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(flexarm_hal_frame_fuzz PRIVATE flexarm_hal flexarm_canopen_slave flexarm_warnings)
endif()
