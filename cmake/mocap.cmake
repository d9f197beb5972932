# Motion-capture component: MocapNodelet (pf_tracker::MocapNodelet, nodelet_plugins.xml), the simulated
# world (mocap_sim, target_sim), benchmark and rostests. The filter and body configuration, and the trajectories,
# are the core libraries pf_tracker_mocap (src/core/mocap/) and pf_tracker_sim (src/core/sim/).

add_library(pf_tracker_mocap_nodelets src/nodelets/mocap_nodelet.cpp)
pf_ros_target(pf_tracker_mocap_nodelets)
install(TARGETS pf_tracker_mocap_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

foreach(tool mocap_sim target_sim bench_mocap)
  add_executable(${tool} src/tools/${tool}.cpp)
  pf_ros_target(${tool})
endforeach()
install(TARGETS mocap_sim target_sim RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # rostests: each is a gtest inside a ROS node, launched with the nodes under test.
  pf_add_rostest_gtest(mocap_sim_pipeline test/integration/mocap_sim_pipeline.test
    test/integration/mocap_pipeline_check.cpp)
  pf_add_rostest_gtest(mocap_target_sim test/integration/mocap_target_sim.test
    test/integration/mocap_target_sim_check.cpp)
  foreach(t mocap_sim_pipeline mocap_target_sim)
    if(TARGET ${t})
      target_include_directories(${t} PRIVATE ${PF_ROS_INCLUDES})
      target_link_libraries(${t} pf_tracker_core ${catkin_LIBRARIES} pf_tracker_warnings)
      add_dependencies(${t} ${PF_ROS_DEPS} pf_tracker_mocap_nodelets mocap_sim target_sim)
    endif()
  endforeach()
  find_package(roslaunch REQUIRED)
  foreach(f mocap mocap_sim target_sim)
    roslaunch_add_file_check(launch/${f}.launch)
  endforeach()
endif()
