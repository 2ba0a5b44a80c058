# Cortex-M4F cross build, QEMU run and the heap-is-a-link-error negative test (docs/cross.md).
# Host-side CTests driving the scripts in tools/cross/ against a cross tree of their own
# at ${CMAKE_BINARY_DIR}/m4f (preset cortex-m4f, configured with -B). Label: cross.
# Each script exits 77 (skipped) only if arm-none-eabi-g++ is not installed.
#   ctest -L cross --output-on-failure

set(_cross_tools ${PROJECT_SOURCE_DIR}/tools/cross)
set(_m4f_dir ${CMAKE_BINARY_DIR}/m4f)
set(_m4f_elf ${_m4f_dir}/firmware/board/cortex_m4f/flexarm_fw_m4f.elf)

# Bit-exact checksum of compute_model<float> on the four states of
# firmware/board/cortex_m4f/main.cpp, as computed on the M4 (newlib sinf/cosf,
# -ffp-contract=off). A change of model.hpp's arithmetic changes it: update it here after
# checking the run's worst_err_vs_double is still small.
set(FLEXARM_M4F_MODEL_CHECKSUM "0x23c7597b" CACHE STRING
    "expected compute_model<float> checksum printed by flexarm_fw_m4f.elf")

# (a) configure + build the image. Fixture setup for everything below.
add_test(NAME cross.m4f_build COMMAND ${_cross_tools}/build-m4f.sh ${_m4f_dir})
set_tests_properties(cross.m4f_build PROPERTIES
  FIXTURES_SETUP flexarm_m4f_tree TIMEOUT 1200)

# (b) run under qemu-system-arm -M mps2-an386: exit 0, self-check, checksum.
add_test(NAME cross.m4f_qemu_run COMMAND ${_cross_tools}/qemu-test.sh ${_m4f_elf})
add_test(NAME cross.m4f_qemu_model_checksum
         COMMAND ${_cross_tools}/qemu-test.sh ${_m4f_elf} ${FLEXARM_M4F_MODEL_CHECKSUM})

# (c) heap negative test: new int[4] and Eigen::MatrixXf must not link; the control
# probe (same flags, linker script and start-up, no allocation) must.
add_test(NAME cross.heap_probe_control
         COMMAND ${_cross_tools}/heap-link-test.sh ${_m4f_dir} none link)
add_test(NAME cross.heap_link_error_new
         COMMAND ${_cross_tools}/heap-link-test.sh ${_m4f_dir} new fail)
add_test(NAME cross.heap_link_error_matrixxf
         COMMAND ${_cross_tools}/heap-link-test.sh ${_m4f_dir} matrixxf fail)

set_tests_properties(cross.m4f_qemu_run cross.m4f_qemu_model_checksum
  cross.heap_probe_control cross.heap_link_error_new cross.heap_link_error_matrixxf
  PROPERTIES FIXTURES_REQUIRED flexarm_m4f_tree TIMEOUT 300)

set_tests_properties(cross.m4f_build cross.m4f_qemu_run cross.m4f_qemu_model_checksum
  cross.heap_probe_control cross.heap_link_error_new cross.heap_link_error_matrixxf
  PROPERTIES LABELS cross SKIP_RETURN_CODE 77
  # one ninja at a time in the shared cross tree
  RESOURCE_LOCK flexarm_m4f_tree)
