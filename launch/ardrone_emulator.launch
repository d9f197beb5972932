<!-- Emulated AR.Drone 2.0 fleet in one process. Each drone binds its own loopback address on the
     real ports (5554/5556 UDP, 5559 TCP); ground truth on /sim/<name>/truth.
     roslaunch pf_tracker ardrone_emulator.launch
     roslaunch pf_tracker ardrone_emulator.launch drones:="[{name: a, ip: 127.0.0.2, x: 0, y: 0, z: 0, yaw: 0}, {name: b, ip: 127.0.0.3, x: 2, y: 0, z: 0, yaw: 1.57}]" -->
<launch>
  <arg name="drones" default="[{name: drone1, ip: 127.0.0.2, x: 0.0, y: 0.0, z: 0.0, yaw: 0.0}]"/>
  <arg name="command_latency" default="0.1"/>   <!-- [s] -->
  <arg name="takeoff_altitude" default="0.8"/>  <!-- [m] -->
  <arg name="battery_start" default="100"/>     <!-- [%] -->
  <arg name="battery_flight_minutes" default="12"/>
  <arg name="wind_gust" default="0.0"/>         <!-- gust acceleration std dev [m/s^2], 0 = calm -->
  <arg name="wind_seed" default="1"/>           <!-- drone i uses wind_seed + i -->
  <arg name="world_frame" default="world"/>
  <arg name="publish_rate" default="100"/>      <!-- truth/status [Hz] -->
  <arg name="output" default="screen"/>

  <node pkg="pf_tracker" type="ardrone_emulator" name="ardrone_emulator" output="$(arg output)">
    <rosparam param="drones" subst_value="true">$(arg drones)</rosparam>
    <param name="command_latency" value="$(arg command_latency)" type="double"/>
    <param name="takeoff_altitude" value="$(arg takeoff_altitude)" type="double"/>
    <param name="battery_start" value="$(arg battery_start)" type="double"/>
    <param name="battery_flight_minutes" value="$(arg battery_flight_minutes)" type="double"/>
    <param name="wind_gust" value="$(arg wind_gust)" type="double"/>
    <param name="wind_seed" value="$(arg wind_seed)" type="int"/>
    <param name="world_frame" value="$(arg world_frame)"/>
    <param name="publish_rate" value="$(arg publish_rate)" type="double"/>
  </node>
</launch>
