<!-- The rviz scene: VisualizationNodelet publishing /visualization/markers (drones, targets, obstacles,
     standoff circles, field vectors, trails). Drones are discovered from */controller/state unless
     `drones` lists them. By default it runs as its own process (visualization_node, the same class),
     so that drawing never competes with the control path; manager:=/pf_manager loads it there instead. -->
<launch>
  <arg name="drones" default="[]"/>                     <!-- e.g. "[drone1, drone2]"; [] = discover -->
  <arg name="bodies_topic" default="/mocap/bodies"/>    <!-- pf_tracker/BodyArray from MocapNodelet -->
  <arg name="frame_id" default="world"/>
  <arg name="hull_radius_m" default="0.3"/>           <!-- as obstacle_map.launch -->
  <arg name="standoff_radius_m" default="1.0"/>
  <arg name="trail_horizon_s" default="20.0"/>
  <arg name="vector_scale_s" default="1.0"/>
  <arg name="publish_rate_hz" default="10.0"/>
  <arg name="manager" default=""/>                      <!-- "" = own process; else a nodelet manager -->

  <node if="$(eval manager == '')" pkg="pf_tracker" type="visualization_node" name="visualization" output="log">
    <rosparam param="drones" subst_value="true">$(arg drones)</rosparam>
    <param name="bodies_topic" value="$(arg bodies_topic)"/>
    <param name="frame_id" value="$(arg frame_id)"/>
    <param name="hull_radius_m" value="$(arg hull_radius_m)"/>
    <param name="standoff_radius_m" value="$(arg standoff_radius_m)"/>
    <param name="trail_horizon_s" value="$(arg trail_horizon_s)"/>
    <param name="vector_scale_s" value="$(arg vector_scale_s)"/>
    <param name="publish_rate_hz" value="$(arg publish_rate_hz)"/>
  </node>
  <node unless="$(eval manager == '')" pkg="nodelet" type="nodelet" name="visualization" output="log"
        args="load pf_tracker/VisualizationNodelet $(arg manager)">
    <rosparam param="drones" subst_value="true">$(arg drones)</rosparam>
    <param name="bodies_topic" value="$(arg bodies_topic)"/>
    <param name="frame_id" value="$(arg frame_id)"/>
    <param name="hull_radius_m" value="$(arg hull_radius_m)"/>
    <param name="standoff_radius_m" value="$(arg standoff_radius_m)"/>
    <param name="trail_horizon_s" value="$(arg trail_horizon_s)"/>
    <param name="vector_scale_s" value="$(arg vector_scale_s)"/>
    <param name="publish_rate_hz" value="$(arg publish_rate_hz)"/>
  </node>
</launch>
