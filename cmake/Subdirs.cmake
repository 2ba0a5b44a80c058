# flexarm_add_subdirectories(<dir>... [ADDED_ELSEWHERE <dir>...]): add the listed folders,
# in order, and fail the configure if a folder below the current one has a CMakeLists.txt
# but is not listed (nor named as ADDED_ELSEWHERE), so that a new test or tool folder is
# never silently left out of the build. The lists are explicit: no globbing decides what
# is built; the glob below only checks.
function(flexarm_add_subdirectories)
  cmake_parse_arguments(PARSE_ARGV 0 _arg "" "" "ADDED_ELSEWHERE")
  foreach(_d IN LISTS _arg_UNPARSED_ARGUMENTS)
    add_subdirectory(${_d})
  endforeach()
  # The guard only looks; it adds nothing.
  file(GLOB_RECURSE _found LIST_DIRECTORIES false RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
    ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
  foreach(_f IN LISTS _found)
    get_filename_component(_dir ${_f} DIRECTORY)
    set(_covered FALSE)
    foreach(_d IN LISTS _arg_UNPARSED_ARGUMENTS _arg_ADDED_ELSEWHERE)
      if(_dir STREQUAL _d OR _dir MATCHES "^${_d}/")
        set(_covered TRUE)
      endif()
    endforeach()
    if(NOT _covered)
      message(FATAL_ERROR "${CMAKE_CURRENT_SOURCE_DIR}/${_dir} has a CMakeLists.txt but is not "
        "listed in ${CMAKE_CURRENT_LIST_FILE}: add it to the flexarm_add_subdirectories() list")
    endif()
  endforeach()
endfunction()
