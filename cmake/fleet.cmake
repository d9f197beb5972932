# Fleet component: FormationNodelet (lib/libpf_tracker_fleet_nodelets) and its rostest. The logic
# (slot geometry, minimum-travel assignment, membership) is the core library pf_tracker_fleet
# (src/core/fleet/); the fleet node itself is scripts/fleet_manager.py (controller.cmake installs it).
add_library(pf_tracker_fleet_nodelets src/nodelets/formation_nodelet.cpp)
pf_ros_target(pf_tracker_fleet_nodelets)
install(TARGETS pf_tracker_fleet_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# ---- rostest: three drones in a formation follow the walking person, leave and join ----
if(CATKIN_ENABLE_TESTING)
  pf_add_rostest(test/integration/fleet_formation.test
    DEPENDENCIES pf_tracker_fleet_nodelets pf_tracker_controller_nodelets)
endif()

# The fleet at scale in the core: 10/50/100 drones, separation and cost per drone step (make bench).
add_executable(bench_fleet src/tools/bench_fleet.cpp)
target_link_libraries(bench_fleet pf_tracker_core pf_tracker_warnings)
set_target_properties(bench_fleet PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
install(PROGRAMS scripts/formation_demo.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
