# The dependency direction, checked at configure time (docs/architecture.md, "Layers").
#
# Every folder with a CMakeLists.txt is a library folder or an executable folder. A target
# may link only
#   - libraries of a lower layer or of its own folder (the table below), and
#   - never an executable, and never a library defined in another executable's folder.
# Include directories follow the same rule: no target's include path points into another
# executable's folder. flexarm_check_layering() runs at the end of the top-level
# CMakeLists.txt, when every target exists; a violation stops the configure.
# tests/unit/arch checks that a deliberate violation is caught (FLEXARM_LAYERING_PROBE).

# Folder (relative to the source root) -> layer. A library may link only libraries of
# layers <= its own; folders not listed (executables, tests) may link any library.
set(FLEXARM_LAYERS
  "hal=0"
  "firmware=1"
  "plant_sim=2"          # MuJoCo plant, emulated nodes: hal only
  "tools/simlib=3"       # scenarios, run loop, recorder: firmware (+ the MuJoCo plant)
  "can_bridge=4"         # SocketCAN port, the controller loop: hal, firmware, simlib
  "tools/simlib_canopen=5")

function(_flexarm_targets_in dir out)
  get_property(_t DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(_subs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(_s IN LISTS _subs)
    _flexarm_targets_in(${_s} _st)
    list(APPEND _t ${_st})
  endforeach()
  set(${out} ${_t} PARENT_SCOPE)
endfunction()

# The layer of a folder, or -1 when the folder is not in FLEXARM_LAYERS.
function(_flexarm_layer_of dir out)
  file(RELATIVE_PATH _rel ${PROJECT_SOURCE_DIR} ${dir})
  set(_layer -1)
  set(_best "")
  foreach(_entry IN LISTS FLEXARM_LAYERS)
    string(REPLACE "=" ";" _kv ${_entry})
    list(GET _kv 0 _prefix)
    list(GET _kv 1 _n)
    string(LENGTH "${_prefix}" _len)
    string(LENGTH "${_best}" _blen)
    if((_rel STREQUAL _prefix OR _rel MATCHES "^${_prefix}/") AND _len GREATER _blen)
      set(_layer ${_n})
      set(_best ${_prefix})
    endif()
  endforeach()
  set(${out} ${_layer} PARENT_SCOPE)
endfunction()

# FLEXARM_LAYERING_PROBE (tests/unit/arch only): add one deliberate violation, which the
# check must refuse: upward (hal links firmware), executable (flexarm_ctl_loop links
# flexarm-sim), include (flexarm_simlib includes tools/flexarm_sim/src).
set(FLEXARM_LAYERING_PROBE "" CACHE STRING "tests only: add a deliberate layering violation")

function(flexarm_check_layering)
  if(FLEXARM_LAYERING_PROBE STREQUAL "upward")
    target_link_libraries(flexarm_hal PRIVATE flexarm_firmware)
  elseif(FLEXARM_LAYERING_PROBE STREQUAL "executable")
    target_link_libraries(flexarm_ctl_loop PRIVATE flexarm-sim)
  elseif(FLEXARM_LAYERING_PROBE STREQUAL "include")
    target_include_directories(flexarm_simlib PRIVATE ${PROJECT_SOURCE_DIR}/tools/flexarm_sim/src)
  elseif(NOT FLEXARM_LAYERING_PROBE STREQUAL "")
    message(FATAL_ERROR "FLEXARM_LAYERING_PROBE: unknown value '${FLEXARM_LAYERING_PROBE}'")
  endif()
  _flexarm_targets_in(${PROJECT_SOURCE_DIR} _targets)
  set(_exe_dirs "")
  foreach(_t IN LISTS _targets)
    get_target_property(_type ${_t} TYPE)
    if(_type STREQUAL "EXECUTABLE")
      get_target_property(_d ${_t} SOURCE_DIR)
      list(APPEND _exe_dirs ${_d})
    endif()
  endforeach()
  list(REMOVE_DUPLICATES _exe_dirs)

  set(_errors "")
  set(_checked 0)
  foreach(_t IN LISTS _targets)
    get_target_property(_type ${_t} TYPE)
    if(_type STREQUAL "UTILITY")
      continue()
    endif()
    math(EXPR _checked "${_checked} + 1")
    get_target_property(_dir ${_t} SOURCE_DIR)
    _flexarm_layer_of(${_dir} _layer)
    if(_dir IN_LIST _exe_dirs)
      set(_layer -1)  # executables (and helpers in their folders) may link any library
    endif()
    set(_libs "")
    foreach(_prop LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
      get_target_property(_l ${_t} ${_prop})
      if(_l)
        list(APPEND _libs ${_l})
      endif()
    endforeach()
    foreach(_lib IN LISTS _libs)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" _lib "${_lib}")
      if(NOT TARGET ${_lib})
        if(_lib MATCHES "^flexarm[_:-]")  # a misspelt or never-added flexarm library
          list(APPEND _errors "${_t} links ${_lib}, which is not a target (folder not added?)")
        endif()
        continue()
      endif()
      get_target_property(_alias ${_lib} ALIASED_TARGET)
      if(_alias)
        set(_lib ${_alias})
      endif()
      get_target_property(_imported ${_lib} IMPORTED)
      if(_imported)
        continue()
      endif()
      get_target_property(_ltype ${_lib} TYPE)
      get_target_property(_ldir ${_lib} SOURCE_DIR)
      file(RELATIVE_PATH _rdir ${PROJECT_SOURCE_DIR} ${_dir})
      file(RELATIVE_PATH _rldir ${PROJECT_SOURCE_DIR} ${_ldir})
      if(_ldir STREQUAL PROJECT_SOURCE_DIR)
        continue()  # build-setting targets of cmake/ (flexarm_warnings, flexarm_embedded)
      endif()
      if(_ltype STREQUAL "EXECUTABLE")
        list(APPEND _errors "${_t} (${_rdir}) links the executable ${_lib}")
      elseif(NOT _ldir STREQUAL _dir AND _ldir IN_LIST _exe_dirs)
        list(APPEND _errors "${_t} (${_rdir}) links ${_lib}, defined in the executable folder ${_rldir}")
      elseif(_layer GREATER_EQUAL 0)
        _flexarm_layer_of(${_ldir} _llayer)
        if(_llayer LESS 0 OR _llayer GREATER _layer)
          list(APPEND _errors "${_t} (${_rdir}, layer ${_layer}) links ${_lib} (${_rldir}, layer ${_llayer}): a library may link only its own or lower layers")
        endif()
      endif()
    endforeach()
    get_target_property(_incs ${_t} INCLUDE_DIRECTORIES)
    if(_incs)
      foreach(_inc IN LISTS _incs)
        foreach(_ed IN LISTS _exe_dirs)
          if(NOT _ed STREQUAL _dir AND _inc MATCHES "^${_ed}(/|$)")
            file(RELATIVE_PATH _red ${PROJECT_SOURCE_DIR} ${_ed})
            list(APPEND _errors "${_t} includes ${_inc}, inside the executable folder ${_red}")
          endif()
        endforeach()
      endforeach()
    endif()
  endforeach()
  list(LENGTH _errors _n)
  if(_n GREATER 0)
    list(JOIN _errors "\n  " _msg)
    message(FATAL_ERROR "layering: ${_n} violations of the dependency direction (cmake/Layering.cmake):\n  ${_msg}")
  endif()
  message(STATUS "layering: ${_checked} targets checked, 0 violations")
endfunction()
