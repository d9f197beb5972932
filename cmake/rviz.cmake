# rviz plugin "pf_tracker control" (Qt5 panel), library lib/libpf_tracker_rviz (rviz_plugins.xml).
find_package(Qt5 REQUIRED COMPONENTS Core Widgets)
set(CMAKE_AUTOMOC ON)
add_library(pf_tracker_rviz
  src/rviz/control_panel.cpp
  src/rviz/control_panel.hpp
  src/rviz/background_worker.hpp)
target_include_directories(pf_tracker_rviz PRIVATE ${PF_ROS_INCLUDES})
target_link_libraries(pf_tracker_rviz pf_tracker_core ${catkin_LIBRARIES} Qt5::Core Qt5::Widgets pf_tracker_warnings)
add_dependencies(pf_tracker_rviz ${PF_ROS_DEPS})
set(CMAKE_AUTOMOC OFF)

install(TARGETS pf_tracker_rviz
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # Offscreen GUI tests (Xvfb + rviz + xdotool), see test/render/.
  pf_add_rostest(test/integration/render_panel.test)
  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch/rviz.launch)
  roslaunch_add_file_check(launch/visualization.launch)
  pf_add_rostest(test/integration/render_full_stack.test)
  catkin_add_gtest(test_background_worker test/render/test_background_worker.cpp)
  target_link_libraries(test_background_worker gtest_main pthread pf_tracker_warnings)
endif()
