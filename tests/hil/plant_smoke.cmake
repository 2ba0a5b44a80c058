# flexarm-plant on a real vcan (boot-up, SDO upload, TPDOs on SYNC); included from
# CMakeLists.txt. Needs: user-mode-linux kmod can-utils iproute2.
add_test(NAME hil.plant_smoke
  COMMAND ${_with_vcan} --timeout 120 -- ${CMAKE_CURRENT_SOURCE_DIR}/plant_smoke.sh
          $<TARGET_FILE:flexarm-plant> ${_hil_out})
set_tests_properties(hil.plant_smoke PROPERTIES LABELS "hil" TIMEOUT 180)
