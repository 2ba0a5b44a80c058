# Closed-loop acceptance tests of the control law against the independent MuJoCo plant
# (paper Sec. IV.C, Figs. 3, 4, 6, 7). Deterministic; nothing is timed.
if(NOT TARGET flexarm_simlib)
  return()
endif()
add_executable(flexarm_closed_loop_tests closed_loop_test.cpp)
target_link_libraries(flexarm_closed_loop_tests PRIVATE flexarm_simlib GTest::gtest_main flexarm_warnings)
gtest_discover_tests(flexarm_closed_loop_tests PROPERTIES LABELS "closed_loop" DISCOVERY_TIMEOUT 60)

# The fold planner over the path family (issue 13): one planning pass (20-25 model runs
# per fold) and two MuJoCo runs per case; 24 s CPU for the seven cases (minutes of wall
# time on a loaded machine, 70 s per case under ASan), so labelled slow: the release test
# preset runs it, the ASan preset leaves it out. One label only: gtest_discover_tests
# splits a list value ("closed_loop;slow" became "closed_loop" and ASan ran it).
add_executable(flexarm_fold_planner_tests fold_planner_test.cpp)
target_link_libraries(flexarm_fold_planner_tests PRIVATE flexarm_simlib GTest::gtest_main flexarm_warnings)
gtest_discover_tests(flexarm_fold_planner_tests PROPERTIES LABELS "slow" DISCOVERY_TIMEOUT 60)
