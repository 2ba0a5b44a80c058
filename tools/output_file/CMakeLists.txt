# flexarm_output_file: output files written under a temporary name and renamed when
# complete, never through a symbolic link (output_file.hpp). A host library folder (POSIX
# open/rename) used by flexarm_plant_nodes' truth log, flexarm_simlib's recorders and
# flexarm-ctl. Layer 2 in cmake/Layering.cmake: below plant_sim/nodes and tools/simlib.
add_library(flexarm_output_file STATIC src/output_file.cpp)
target_include_directories(flexarm_output_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flexarm_output_file PRIVATE flexarm_warnings)
