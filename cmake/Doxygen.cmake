# Doxygen output for the /// comments: `cmake --build <tree> --target flexarm_doxygen`
# writes <tree>/doxygen/html/index.html. The public headers of the firmware, the HAL, the
# bridges, the plant and the simulation library (the API a user programs against); the
# docs/ pages are Markdown read on their own. Warnings are errors (lint.doxygen).
find_package(Doxygen QUIET)
if(NOT DOXYGEN_FOUND)
  message(STATUS "doxygen not found: no flexarm_doxygen target (tools/setup.sh installs it)")
  return()
endif()
set(DOXYGEN_PROJECT_NAME "flexarm")
set(DOXYGEN_PROJECT_BRIEF "Momentum-conserving path tracking through dynamic singularities: fixed-point controller firmware")
set(DOXYGEN_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/doxygen)
set(DOXYGEN_EXTRACT_ALL YES)
set(DOXYGEN_EXTRACT_PRIVATE NO)
set(DOXYGEN_EXTRACT_STATIC YES)
set(DOXYGEN_WARN_IF_UNDOCUMENTED NO)
set(DOXYGEN_WARN_AS_ERROR FAIL_ON_WARNINGS)
set(DOXYGEN_GENERATE_LATEX NO)
set(DOXYGEN_HAVE_DOT NO)
set(DOXYGEN_QUIET YES)
set(DOXYGEN_FULL_PATH_NAMES YES)
set(DOXYGEN_STRIP_FROM_PATH ${PROJECT_SOURCE_DIR})
set(DOXYGEN_EXCLUDE_SYMBOLS "detail" "Eigen")
set(DOXYGEN_FILE_PATTERNS "*.hpp")
doxygen_add_docs(flexarm_doxygen
  ${PROJECT_SOURCE_DIR}/firmware/include
  ${PROJECT_SOURCE_DIR}/hal/include
  ${PROJECT_SOURCE_DIR}/can_bridge/include
  ${PROJECT_SOURCE_DIR}/can_bridge/ctl_loop/include
  ${PROJECT_SOURCE_DIR}/plant_sim/include
  ${PROJECT_SOURCE_DIR}/plant_sim/nodes/include
  ${PROJECT_SOURCE_DIR}/tools/simlib/include
  COMMENT "Doxygen: ${CMAKE_BINARY_DIR}/doxygen/html/index.html")
