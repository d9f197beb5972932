# Obstacle map component: ObstacleMapNodelet (lib/libpf_tracker_map_nodelets), the make_map tool,
# the benchmark against FCL and DynamicEDT3D, and the rostest. The logic (ObstacleMap, DistanceField,
# map config, map builder) is the core library pf_tracker_map (src/core/map/).
find_package(dynamicEDT3D REQUIRED)

# ---- nodelet (pf_tracker::ObstacleMapNodelet, nodelet_plugins.xml) ----
if(EXISTS ${PROJECT_SOURCE_DIR}/src/nodelets/obstacle_map_nodelet.cpp)
  add_library(pf_tracker_map_nodelets src/nodelets/obstacle_map_nodelet.cpp)
  pf_ros_target(pf_tracker_map_nodelets)
  install(TARGETS pf_tracker_map_nodelets
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
endif()

# ---- make_map: YAML of solids -> .bt ----
add_executable(make_map src/tools/make_map.cpp)
target_link_libraries(make_map pf_tracker_core pf_tracker_warnings)
install(TARGETS make_map RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# ---- benchmark (make bench) ----
add_executable(bench_obstacle_map src/tools/bench_obstacle_map.cpp)
target_include_directories(bench_obstacle_map PRIVATE ${DYNAMICEDT3D_INCLUDE_DIRS})
target_link_directories(bench_obstacle_map PRIVATE ${DYNAMICEDT3D_LIBRARY_DIRS})
target_link_libraries(bench_obstacle_map pf_tracker_core ${DYNAMICEDT3D_LIBRARIES} pf_tracker_warnings)
target_compile_definitions(bench_obstacle_map PRIVATE PF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# ---- rostest: the nodelet publishes obstacles per drone and reacts to the services ----
if(CATKIN_ENABLE_TESTING AND EXISTS ${PROJECT_SOURCE_DIR}/test/integration/obstacle_map_rostest.cpp)
  pf_add_rostest_gtest(test_obstacle_map_nodelet test/integration/obstacle_map.test
    test/integration/obstacle_map_rostest.cpp)
  target_include_directories(test_obstacle_map_nodelet PRIVATE ${PF_ROS_INCLUDES})
  target_link_libraries(test_obstacle_map_nodelet ${catkin_LIBRARIES} pf_tracker_warnings)
  add_dependencies(test_obstacle_map_nodelet ${PF_ROS_DEPS} pf_tracker_map_nodelets)
endif()
if(CATKIN_ENABLE_TESTING)
  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch/obstacle_map.launch)
endif()
