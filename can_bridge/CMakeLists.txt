# can_bridge: host-side bridges between the hal CanPort interface and real buses.
#   flexarm_socketcan  SocketCAN (Linux raw PF_CAN socket) implementation of hal::CanPort.
#   ctl_loop/          library flexarm_ctl_loop: flexarm-ctl's host adapter of the firmware controller loop
#   ctl/               executable flexarm-ctl (Linux; guards itself)
#   protocol/          EDS and DBC files (no build)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_library(flexarm_socketcan STATIC src/socketcan_port.cpp src/filter_drop_counter.cpp src/monotonic_clock.cpp)
  add_library(flexarm::socketcan ALIAS flexarm_socketcan)
  target_include_directories(flexarm_socketcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(flexarm_socketcan PUBLIC flexarm_hal PRIVATE flexarm_warnings)
  target_compile_features(flexarm_socketcan PUBLIC cxx_std_20)
else()
  message(STATUS "can_bridge: not Linux, flexarm_socketcan (SocketCAN) not built")
endif()

include(${PROJECT_SOURCE_DIR}/cmake/Subdirs.cmake)
flexarm_add_subdirectories(ctl_loop ctl)
