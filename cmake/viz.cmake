# Visualisation nodelet: the rviz scene (drones, targets, obstacles, field vectors, trails) as markers.
add_library(pf_tracker_viz_nodelets
  src/nodelets/visualization_nodelet.cpp
  src/nodelets/visualization_markers.cpp)
target_include_directories(pf_tracker_viz_nodelets PRIVATE ${PF_ROS_INCLUDES})
target_link_libraries(pf_tracker_viz_nodelets pf_tracker_core ${catkin_LIBRARIES} pf_tracker_warnings)
add_dependencies(pf_tracker_viz_nodelets ${PF_ROS_DEPS})

install(TARGETS pf_tracker_viz_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
