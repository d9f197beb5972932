<!-- AR.Drone 2.0 driver (ardrone_autonomy interface) for one drone, in namespace $(arg drone).
     Real drone:  roslaunch pf_tracker ardrone_driver.launch drone_ip:=192.168.1.1
     Emulator:    roslaunch pf_tracker ardrone_driver.launch drone_ip:=127.0.0.2
     In an existing nodelet manager: manager:=<manager name>. -->
<launch>
  <arg name="drone" default="drone1"/>
  <arg name="drone_ip" default="192.168.1.1"/>
  <arg name="manager" default=""/>
  <arg name="looprate" default="50"/>              <!-- ROS publish loop [Hz] (navdata if not realtime, camera TF / 5) -->
  <arg name="realtime_navdata" default="true"/>    <!-- publish every packet as it arrives (ardrone.launch sets true) -->
  <arg name="command_rate" default="50"/>          <!-- REF+PCMD rate [Hz], >= 33.4 (every <= 30 ms) -->
  <arg name="euler_angle_max" default="0.21"/>     <!-- tilt at cmd_vel.linear.x/y = 1 [rad], <= 0.52 -->
  <arg name="control_vz_max" default="700"/>       <!-- climb rate at linear.z = 1 [mm/s], 200..2000 -->
  <arg name="control_yaw" default="1.75"/>         <!-- yaw rate at angular.z = 1 [rad/s], 0.7..6.11 -->
  <arg name="altitude_max" default="3000"/>        <!-- [mm], 500..10000 -->
  <arg name="outdoor" default="false"/>
  <arg name="flight_without_shell" default="false"/>
  <arg name="navdata_demo" default="false"/>       <!-- true: 15 Hz demo navdata; false: 200 Hz, all options -->
  <arg name="cmd_vel_timeout" default="0.3"/>      <!-- older cmd_vel -> the drone's own hover [s] -->
  <arg name="navdata_timeout" default="0.5"/>      <!-- silent navdata -> link lost, re-subscribe [s] -->
  <arg name="drone_frame_id" default="ardrone_base"/>  <!-- frames <tf_prefix>/<id>_link, _frontcam, _bottomcam -->
  <arg name="tf_prefix" default=""/>               <!-- ardrone_autonomy's tf_prefix; give each drone of a fleet its own -->
  <arg name="output" default="screen"/>
  <arg name="machine" default=""/>                <!-- a <machine> of the launch; "" = this one -->
  <arg name="respawn" default="false"/>            <!-- restart the driver (or its loader) when it dies -->
  <arg name="respawn_delay" default="1.0"/>        <!-- [s] -->

  <group ns="$(arg drone)">
    <node pkg="nodelet" type="nodelet" name="ardrone_driver" output="$(arg output)" machine="$(arg machine)"
          respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)"
          args="$(eval ('standalone pf_tracker/ArdroneDriverNodelet' if manager == '' else 'load pf_tracker/ArdroneDriverNodelet ' + manager))">
      <param name="drone_ip" value="$(arg drone_ip)"/>
      <param name="looprate" value="$(arg looprate)" type="double"/>
      <param name="realtime_navdata" value="$(arg realtime_navdata)"/>
      <param name="command_rate" value="$(arg command_rate)" type="double"/>
      <param name="tf_prefix" value="$(arg tf_prefix)"/>
      <param name="euler_angle_max" value="$(arg euler_angle_max)" type="double"/>
      <param name="control_vz_max" value="$(arg control_vz_max)" type="double"/>
      <param name="control_yaw" value="$(arg control_yaw)" type="double"/>
      <param name="altitude_max" value="$(arg altitude_max)" type="double"/>
      <param name="outdoor" value="$(arg outdoor)"/>
      <param name="flight_without_shell" value="$(arg flight_without_shell)"/>
      <param name="navdata_demo" value="$(arg navdata_demo)"/>
      <param name="cmd_vel_timeout" value="$(arg cmd_vel_timeout)" type="double"/>
      <param name="navdata_timeout" value="$(arg navdata_timeout)" type="double"/>
      <param name="drone_frame_id" value="$(arg drone_frame_id)"/>
    </node>
  </group>
</launch>
