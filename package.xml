<?xml version="1.0"?>
<package format="2">
  <name>pf_tracker</name>
  <version>0.1.0</version>
  <description>
    Potential-field target tracking and obstacle avoidance for Parrot AR.Drone 2.0 quadrotors
    localized by motion capture: core library, AR.Drone driver and emulator, mocap filter,
    OctoMap/FCL obstacle map, controller nodelets, rviz GUI.
  </description>
  <maintainer email="pf_tracker@example.org">pf_tracker developers</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>interactive_markers</depend>
  <depend>rviz</depend>
  <depend>eigen</depend>
  <depend>liboctomap-dev</depend>
  <depend>libfcl-dev</depend>
  <depend>yaml-cpp</depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
    <rviz plugin="${prefix}/rviz_plugins.xml"/>
  </export>
</package>
