# plant_sim: MuJoCo physics of the flexible-base 3R arm, independent of the controller's
# hand-derived model. Linux host code (heap, exceptions internally; errors by value in the
# API). See docs/plant.md.
# Debian's libmujoco-dev 2.2.2 exports /usr/include/libqhull_r/ as an include directory of
# mujoco::mujoco, but nothing installs it unless libqhull-dev is present (mujoco's public
# headers do not need it). CMake refuses to generate with a missing imported include path,
# so drop non-existent entries here.
get_target_property(_flexarm_mj_inc mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
if(_flexarm_mj_inc)
  set(_flexarm_mj_inc_ok "")
  foreach(_d IN LISTS _flexarm_mj_inc)
    if(EXISTS "${_d}")
      list(APPEND _flexarm_mj_inc_ok "${_d}")
    endif()
  endforeach()
  set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_flexarm_mj_inc_ok}")
endif()

add_library(flexarm_plant STATIC
  src/mujoco_plant.cpp)
target_include_directories(flexarm_plant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(flexarm_plant PRIVATE
  FLEXARM_PLANT_MODEL_PATH="${CMAKE_CURRENT_SOURCE_DIR}/model/flexarm.xml")
target_link_libraries(flexarm_plant
  PUBLIC flexarm_hal Eigen3::Eigen
  PRIVATE mujoco::mujoco flexarm_warnings)

add_subdirectory(canopen_slave)
add_subdirectory(nodes)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")  # flexarm-plant: SocketCAN (can_bridge)
  add_subdirectory(app)
endif()
