# The controller core: heap-free, exception-free, RTTI-free, OS-free.
# Header-only templates on the scalar type; flexarm_firmware compiles the explicit
# instantiations (double, float) with the embedded dialect so every constraint is
# checked on the host build too. It links the hal interfaces and nothing else.
add_library(flexarm_firmware STATIC
  src/instantiations.cpp)
target_include_directories(flexarm_firmware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flexarm_firmware
  PUBLIC flexarm_hal Eigen3::Eigen
  PRIVATE flexarm_embedded flexarm_warnings)
if(CMAKE_CROSSCOMPILING)
  add_subdirectory(board/cortex_m4f)
endif()
