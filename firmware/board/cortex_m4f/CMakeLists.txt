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

# flexarm_no_float_link(<target>): no floating-point routine may be linked (the fixed-point
# image on the Cortex-M3, which has no FPU). Every soft-float entry point of libgcc that GCC
# emits calls to (EABI run-time ABI: arithmetic, comparison, conversion; plus the GCC names
# they alias, complex multiply/divide and __powi) is --wrap'ed to an undefined __wrap_ symbol,
# as the heap is; and libm is not linked at all (-nodefaultlibs, the default libraries
# without -lm), so a libm function is an undefined reference too. A reference only from a
# section that --gc-sections drops is no error (ld resolves __wrap_ only for kept code).
set(FLEXARM_FLOAT_ROUTINES
  __aeabi_fadd __aeabi_fsub __aeabi_frsub __aeabi_fmul __aeabi_fdiv __aeabi_fneg
  __aeabi_fcmpeq __aeabi_fcmplt __aeabi_fcmple __aeabi_fcmpge __aeabi_fcmpgt __aeabi_fcmpun
  __aeabi_cfcmpeq __aeabi_cfcmple __aeabi_cfrcmple
  __aeabi_dadd __aeabi_dsub __aeabi_drsub __aeabi_dmul __aeabi_ddiv __aeabi_dneg
  __aeabi_dcmpeq __aeabi_dcmplt __aeabi_dcmple __aeabi_dcmpge __aeabi_dcmpgt __aeabi_dcmpun
  __aeabi_cdcmpeq __aeabi_cdcmple __aeabi_cdrcmple
  __aeabi_f2d __aeabi_d2f __aeabi_f2iz __aeabi_f2uiz __aeabi_f2lz __aeabi_f2ulz
  __aeabi_d2iz __aeabi_d2uiz __aeabi_d2lz __aeabi_d2ulz
  __aeabi_i2f __aeabi_ui2f __aeabi_l2f __aeabi_ul2f __aeabi_i2d __aeabi_ui2d __aeabi_l2d __aeabi_ul2d
  __addsf3 __subsf3 __mulsf3 __divsf3 __negsf2 __adddf3 __subdf3 __muldf3 __divdf3 __negdf2
  __cmpsf2 __eqsf2 __nesf2 __ltsf2 __lesf2 __gtsf2 __gesf2 __unordsf2
  __cmpdf2 __eqdf2 __nedf2 __ltdf2 __ledf2 __gtdf2 __gedf2 __unorddf2
  __extendsfdf2 __truncdfsf2 __fixsfsi __fixunssfsi __fixsfdi __fixunssfdi __fixdfsi __fixunsdfsi
  __fixdfdi __fixunsdfdi __floatsisf __floatunsisf __floatdisf __floatundisf __floatsidf
  __floatunsidf __floatdidf __floatundidf __powisf2 __powidf2 __mulsc3 __muldc3 __divsc3 __divdc3)
function(flexarm_no_float_link target)
  list(JOIN FLEXARM_FLOAT_ROUTINES ",--wrap=" _w)
  target_link_options(${target} PRIVATE -nodefaultlibs "-Wl,--wrap=${_w}")
  target_link_libraries(${target} PRIVATE -Wl,--start-group stdc++ supc++ c gcc -Wl,--end-group)
endfunction()

# Heap probes for the negative test (tests/unit/cross, tools/cross/heap-link-test.sh):
# never built by default. heap_probe_none must link (control); heap_probe_new and
# heap_probe_matrixxf must FAIL to link with an undefined __wrap_ reference.
foreach(_probe none new matrixxf)
  add_executable(flexarm_m4f_heap_probe_${_probe}.elf EXCLUDE_FROM_ALL heap_probes/${_probe}.cpp)
  target_link_libraries(flexarm_m4f_heap_probe_${_probe}.elf PRIVATE Eigen3::Eigen flexarm_embedded)
  flexarm_m4f_link(flexarm_m4f_heap_probe_${_probe}.elf)
endforeach()

# The trace replay image (docs/cross.md "The whole cycle on two boards"): fw::LockstepRunner<S> on the recorded fig7
# HIL trace, linked in as a generated header; one cycle per 1 kHz SysTick interrupt. Only in
# the board presets (mps2-an386: float, mps2-an385: fixed), which set FLEXARM_TARGET_IMAGE.
option(FLEXARM_TARGET_IMAGE "Build the trace replay image flexarm_target_<board>.elf" OFF)
set(FLEXARM_TARGET_BOARD "mps2-an386" CACHE STRING "QEMU board of the trace replay image")
set(FLEXARM_TARGET_SCALAR "float" CACHE STRING "controller scalar of the trace replay image (float|fixed)")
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
  string(REPLACE "mps2-" "" _short ${FLEXARM_TARGET_BOARD})
  set(_img flexarm_target_${_short}.elf)
  add_executable(${_img} target_main.cpp ${_trace_dir}/target_trace.hpp)
  target_include_directories(${_img} PRIVATE ${_trace_dir})
  target_compile_definitions(${_img} PRIVATE FLEXARM_TARGET_BOARD="${FLEXARM_TARGET_BOARD}")
  if(FLEXARM_TARGET_SCALAR STREQUAL "fixed")
    target_compile_definitions(${_img} PRIVATE FLEXARM_TARGET_FIXED)
  endif()
  target_link_libraries(${_img} PRIVATE flexarm_firmware flexarm_embedded flexarm_warnings)
  flexarm_m4f_link(${_img})
  if(FLEXARM_TARGET_SCALAR STREQUAL "fixed")
    flexarm_no_float_link(${_img})
  endif()
endif()

# Probes for the no-floating-point negative test (tests/target, tools/cross/float-link-test.sh):
# never built by default. float_probe_none must link (control); float_probe_float,
# float_probe_double and float_probe_libm must FAIL to link on an undefined __wrap_ float
# routine or libm function.
foreach(_probe none float double libm)
  add_executable(flexarm_float_probe_${_probe}.elf EXCLUDE_FROM_ALL float_probes/${_probe}.cpp)
  target_link_libraries(flexarm_float_probe_${_probe}.elf PRIVATE flexarm_firmware flexarm_embedded)
  flexarm_m4f_link(flexarm_float_probe_${_probe}.elf)
  flexarm_no_float_link(flexarm_float_probe_${_probe}.elf)
endforeach()
