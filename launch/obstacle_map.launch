<launch>
  <!-- Obstacle map for a fleet: publishes /<drone>/obstacles each time /<drone>/odom arrives.
       roslaunch pf_tracker obstacle_map.launch drones:="[drone1, drone2]"
       Pass manager:=<name> to load into an existing nodelet manager (zero-copy with the controllers). -->
  <arg name="config_file" default="$(find pf_tracker)/config/map_paper_lab.yaml"/>
  <arg name="drones" default="[drone1]"/>
  <!-- each drone's own target, in the order of drones ('' for none): not an obstacle for that drone;
       every other target is (avoid_targets) -->
  <arg name="drone_targets" default="[]"/>
  <arg name="avoid_targets" default="true"/>
  <arg name="hull_radius_m" default="0.3"/>
  <arg name="influence_radius_m" default="1.5"/>
  <arg name="world_frame" default="world"/>
  <arg name="bodies_topic" default="bodies"/>
  <arg name="manager" default="obstacle_map_manager"/>
  <arg name="start_manager" default="true"/>
  <!-- a dead map comes back: safe, it reloads its YAML and serves fresh obstacles; meanwhile every
       controller that requires obstacles holds (its own hover) -->
  <arg name="respawn" default="true"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="obstacle_map" args="load pf_tracker/ObstacleMapNodelet $(arg manager)" output="screen"
        respawn="$(arg respawn)" respawn_delay="1.0">
    <param name="config_file" value="$(arg config_file)"/>
    <rosparam param="drones" subst_value="true">$(arg drones)</rosparam>
    <rosparam param="drone_targets" subst_value="true">$(arg drone_targets)</rosparam>
    <param name="avoid_targets" value="$(arg avoid_targets)"/>
    <param name="hull_radius_m" value="$(arg hull_radius_m)"/>
    <param name="influence_radius_m" value="$(arg influence_radius_m)"/>
    <param name="world_frame" value="$(arg world_frame)"/>
    <param name="bodies_topic" value="$(arg bodies_topic)"/>
  </node>
</launch>
