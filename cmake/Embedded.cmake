# Embedded rules for firmware/ and hal/: no exceptions, no RTTI, no heap.
# flexarm_embedded is linked PRIVATE by the firmware and hal libraries: their own
# translation units (explicit template instantiations for double and float) compile
# with the restricted dialect on the host, and the Cortex-M4F cross build
# (cmake/toolchain-arm-none-eabi.cmake) compiles the same sources with the heap made a
# link error. Host consumers (simulator, tests) include the same headers with their
# own flags.
add_library(flexarm_embedded INTERFACE)
target_compile_options(flexarm_embedded INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti -fno-threadsafe-statics>)
target_compile_definitions(flexarm_embedded INTERFACE EIGEN_NO_MALLOC EIGEN_NO_IO)

