# Host tools with a CMake target (benchmarks, simulator front ends) live in tools/<name>/.
file(GLOB _flexarm_tool_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} *)
list(SORT _flexarm_tool_dirs)
foreach(_d IN LISTS _flexarm_tool_dirs)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${_d} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_d}/CMakeLists.txt)
    add_subdirectory(${_d})
  endif()
endforeach()
