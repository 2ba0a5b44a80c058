# Every test directory with a CMakeLists.txt is added: unit/<area>, hil/<area>, fuzz, target.
include(GoogleTest)
file(GLOB _flexarm_test_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
  unit/* hil hil/* fuzz fuzz/* target)
list(SORT _flexarm_test_dirs)
foreach(_d IN LISTS _flexarm_test_dirs)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${_d} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_d}/CMakeLists.txt)
    add_subdirectory(${_d})
  endif()
endforeach()
