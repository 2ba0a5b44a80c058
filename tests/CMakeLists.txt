# The test folders, listed explicitly (cmake/Subdirs.cmake fails the configure when a
# folder with a CMakeLists.txt is missing from this list).
include(GoogleTest)
include(${PROJECT_SOURCE_DIR}/cmake/Subdirs.cmake)
flexarm_add_subdirectories(
  unit/common unit/closed_loop unit/cross unit/cycle unit/fixed unit/hal unit/lint unit/model
  unit/nodes unit/plant unit/sim unit/arch unit/ctl_cli unit/plant_cli
  hil fuzz target)
