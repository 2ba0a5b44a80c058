# Cross toolchain for the Cortex-M4F firmware image (bare metal, newlib, hard float).
# Used by the cortex-m4f configure preset (FLEXARM_FIRMWARE_ONLY=ON: only hal/ and
# firmware/ are configured). Debian packages: gcc-arm-none-eabi, binutils-arm-none-eabi,
# libnewlib-arm-none-eabi, libstdc++-arm-none-eabi-newlib. See docs/cross.md.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(_flexarm_triple arm-none-eabi)
find_program(CMAKE_CXX_COMPILER ${_flexarm_triple}-g++ REQUIRED)
find_program(CMAKE_C_COMPILER ${_flexarm_triple}-gcc REQUIRED)
set(CMAKE_ASM_COMPILER ${CMAKE_C_COMPILER})
find_program(CMAKE_OBJCOPY ${_flexarm_triple}-objcopy)
find_program(CMAKE_SIZE ${_flexarm_triple}-size)

# No OS to link a test executable for: compiler checks build a static library instead.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# The Cortex-M4F dialect. The firmware's own -fno-exceptions/-fno-rtti (cmake/Embedded.cmake)
# are repeated here so every translation unit of the cross build, including the board
# startup code, has them. -ffp-contract=off: bit-identical float results with the host.
# The CPU: Cortex-M4F by default; a board preset may set FLEXARM_ARM_CPU_FLAGS (mps2-an385:
# "-mcpu=cortex-m3 -mthumb -mfloat-abi=soft").
if(DEFINED FLEXARM_ARM_CPU_FLAGS AND NOT FLEXARM_ARM_CPU_FLAGS STREQUAL "")
  set(FLEXARM_M4F_CPU_FLAGS "${FLEXARM_ARM_CPU_FLAGS}")
else()
  set(FLEXARM_M4F_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16")
endif()
set(_flexarm_m4f_flags
  "${FLEXARM_M4F_CPU_FLAGS} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-unwind-tables -fno-asynchronous-unwind-tables -ffp-contract=off")
set(CMAKE_CXX_FLAGS_INIT "${_flexarm_m4f_flags}")
set(CMAKE_C_FLAGS_INIT "${FLEXARM_M4F_CPU_FLAGS} -ffunction-sections -fdata-sections -fno-unwind-tables -fno-asynchronous-unwind-tables -ffp-contract=off")
set(CMAKE_ASM_FLAGS_INIT "${FLEXARM_M4F_CPU_FLAGS}")
# The multilib (thumb/v7e-m+fp/hard) is chosen by the CPU flags at link time too.
set(CMAKE_EXE_LINKER_FLAGS_INIT "${FLEXARM_M4F_CPU_FLAGS}")

# Look for programs on the host, for libraries/headers/packages only in the cross sysroot:
# nothing of the host's /usr is visible to find_package/find_library/find_path.
set(CMAKE_FIND_ROOT_PATH /usr/lib/${_flexarm_triple})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# The one exception: Eigen is header-only, so the host's Eigen3Config.cmake is valid for
# the target. An explicit <Pkg>_DIR is used as is (not re-rooted), so the top-level
# find_package(Eigen3 3.4 REQUIRED NO_MODULE) finds it; its Eigen3::Eigen target only adds
# -isystem /usr/include/eigen3 (no host library, no /usr/include).
set(Eigen3_DIR /usr/share/eigen3/cmake CACHE PATH "Eigen3Config.cmake directory (header-only)")
