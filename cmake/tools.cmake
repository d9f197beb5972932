# Small executables of the core (no ROS): the core-only closed-loop demo and the mismatch sweep's runner.
add_executable(pf_demo_core src/tools/pf_demo_core.cpp)
target_link_libraries(pf_demo_core pf_tracker_core pf_tracker_warnings)
set_target_properties(pf_demo_core PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS pf_demo_core RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# scripts/sweep.py (make sweep) feeds it the grid: one closed-loop run per input line, one JSON record out.
add_executable(pf_sweep_core src/tools/pf_sweep_core.cpp)
target_link_libraries(pf_sweep_core pf_tracker_core pf_tracker_warnings)
set_target_properties(pf_sweep_core PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS pf_sweep_core RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# The core-only safety scenarios (scripts/run_scenarios.py, `make scenarios`).
add_executable(pf_scenarios src/tools/pf_scenarios.cpp)
target_link_libraries(pf_scenarios pf_tracker_core pf_tracker_warnings)
set_target_properties(pf_scenarios PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS pf_scenarios RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
