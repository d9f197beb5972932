# Visualisation nodelet: the rviz scene (drones, targets, obstacles, field vectors, trails) as markers.
add_library(pf_tracker_viz_nodelets
  src/nodelets/visualization_nodelet.cpp
  src/nodelets/visualization_markers.cpp)
pf_ros_target(pf_tracker_viz_nodelets)

install(TARGETS pf_tracker_viz_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

# The same nodelet as a plain node, for launch files without a nodelet manager.
add_executable(visualization_node src/nodelets/visualization_node.cpp)
target_include_directories(visualization_node PRIVATE ${PF_ROS_INCLUDES})
target_link_libraries(visualization_node pf_tracker_viz_nodelets ${catkin_LIBRARIES} pf_tracker_warnings)
add_dependencies(visualization_node pf_tracker_viz_nodelets)
install(TARGETS visualization_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_visualization_markers test/render/test_visualization_markers.cpp)
  target_include_directories(test_visualization_markers PRIVATE ${PF_ROS_INCLUDES})
  target_link_libraries(test_visualization_markers pf_tracker_viz_nodelets ${catkin_LIBRARIES} gtest_main
    pf_tracker_warnings)
endif()
