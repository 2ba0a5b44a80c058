# Cortex-M4F board image for QEMU's mps2-an386 (Cortex-M4 + FPU). Only configured when
# cross compiling (cmake/toolchain-arm-none-eabi.cmake, preset cortex-m4f). See docs/cross.md.
#
# No heap, provably: every image here links with --wrap for each newlib allocation entry
# point and defines none of the __wrap_ symbols, so any reference to malloc/free/calloc/
# realloc/_malloc_r/_free_r/_sbrk/_sbrk_r (operator new, Eigen dynamic matrices, newlib's
# assert/stdio, ...) is an undefined reference at link time.

set(FLEXARM_M4F_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld)

# Start-up code shared by the image and the heap probes (an OBJECT library so the vector
# table object is always linked; KEEP in the linker script keeps it under --gc-sections).
add_library(flexarm_m4f_startup OBJECT startup.cpp semihosting.cpp)
target_include_directories(flexarm_m4f_startup PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(flexarm_m4f_startup PRIVATE flexarm_embedded flexarm_warnings)

# flexarm_m4f_link(<target>): the image link rules (own start-up, own linker script,
# section GC, heap made a link error), a map file and a size report after the link.
function(flexarm_m4f_link target)
  target_link_libraries(${target} PRIVATE flexarm_m4f_startup)
  target_link_options(${target} PRIVATE
    -nostartfiles
    -T${FLEXARM_M4F_LINKER_SCRIPT}
    -Wl,--gc-sections
    -Wl,--wrap=malloc,--wrap=free,--wrap=calloc,--wrap=realloc,--wrap=_malloc_r,--wrap=_free_r,--wrap=_sbrk,--wrap=_sbrk_r
    -Wl,-Map=$<TARGET_FILE:${target}>.map)
  set_property(TARGET ${target} APPEND PROPERTY LINK_DEPENDS ${FLEXARM_M4F_LINKER_SCRIPT})
  if(CMAKE_SIZE)
    add_custom_command(TARGET ${target} POST_BUILD
      COMMAND ${CMAKE_SIZE} $<TARGET_FILE:${target}>
      VERBATIM)
  endif()
endfunction()


add_executable(flexarm_fw_m4f.elf main.cpp)
target_link_libraries(flexarm_fw_m4f.elf PRIVATE flexarm_firmware flexarm_embedded flexarm_warnings)
flexarm_m4f_link(flexarm_fw_m4f.elf)

# Heap probes for the negative test (tests/unit/cross, tools/cross/heap-link-test.sh):
# never built by default. heap_probe_none must link (control); heap_probe_new and
# heap_probe_matrixxf must FAIL to link with an undefined __wrap_ reference.
foreach(_probe none new matrixxf)
  add_executable(flexarm_m4f_heap_probe_${_probe}.elf EXCLUDE_FROM_ALL heap_probes/${_probe}.cpp)
  target_link_libraries(flexarm_m4f_heap_probe_${_probe}.elf PRIVATE Eigen3::Eigen flexarm_embedded)
  flexarm_m4f_link(flexarm_m4f_heap_probe_${_probe}.elf)
endforeach()

# The trace replay image (docs/target-notes.md): fw::LockstepRunner<float> on the recorded
# fig7 HIL bus trace, linked in as a generated header; one cycle per 1 kHz SysTick interrupt.
# Only in the board presets (mps2-an386), which set FLEXARM_TARGET_IMAGE.
option(FLEXARM_TARGET_IMAGE "Build the trace replay image flexarm_target_<board>.elf" OFF)
if(FLEXARM_TARGET_IMAGE)
  find_program(FLEXARM_PYTHON3 python3 REQUIRED)
  find_program(FLEXARM_XZ xz REQUIRED)
  set(FLEXARM_TARGET_TRACE_LOG ${PROJECT_SOURCE_DIR}/tests/target/data/fig7-hil-lockstep.candump.log.xz
      CACHE FILEPATH "candump log (.xz) of the lock-step HIL run the target image replays")
  set(_trace_dir ${CMAKE_CURRENT_BINARY_DIR}/target_trace)
  set(_trace_conv ${PROJECT_SOURCE_DIR}/tools/trace/candump_to_trace.py)
  add_custom_command(
    OUTPUT ${_trace_dir}/target_trace.hpp
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_trace_dir}
    COMMAND ${FLEXARM_XZ} -dkc ${FLEXARM_TARGET_TRACE_LOG} > ${_trace_dir}/candump.log
    COMMAND ${FLEXARM_PYTHON3} ${_trace_conv} ${_trace_dir}/candump.log --header ${_trace_dir}/target_trace.hpp
    DEPENDS ${FLEXARM_TARGET_TRACE_LOG} ${_trace_conv}
    COMMENT "trace header from ${FLEXARM_TARGET_TRACE_LOG}"
    VERBATIM)
  add_executable(flexarm_target_an386.elf target_main.cpp ${_trace_dir}/target_trace.hpp)
  target_include_directories(flexarm_target_an386.elf PRIVATE ${_trace_dir})
  target_compile_definitions(flexarm_target_an386.elf PRIVATE FLEXARM_TARGET_BOARD="mps2-an386")
  target_link_libraries(flexarm_target_an386.elf PRIVATE flexarm_firmware flexarm_embedded flexarm_warnings)
  flexarm_m4f_link(flexarm_target_an386.elf)
endif()
