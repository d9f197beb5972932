<!-- rviz with the pf_tracker scene and the "pf_tracker control" panel, plus the visualisation node.
     Include it from full_stack.launch (rviz:=true) or run it against a running stack. -->
<launch>
  <arg name="config" default="$(find pf_tracker)/rviz/pf_tracker.rviz"/>
  <arg name="visualization" default="true"/>            <!-- also start the marker publisher -->
  <arg name="bodies_topic" default="/mocap/bodies"/>
  <arg name="hull_radius_m" default="0.3"/>           <!-- as obstacle_map.launch -->
  <arg name="standoff_radius_m" default="1.0"/>
  <arg name="required" default="false"/>                <!-- true: closing rviz ends the launch -->

  <include if="$(arg visualization)" file="$(find pf_tracker)/launch/visualization.launch">
    <arg name="bodies_topic" value="$(arg bodies_topic)"/>
    <arg name="hull_radius_m" value="$(arg hull_radius_m)"/>
    <arg name="standoff_radius_m" value="$(arg standoff_radius_m)"/>
  </include>
  <!-- a fixed node name: the panel's layout topic is then /rviz/pf_tracker_control/layout -->
  <node pkg="rviz" type="rviz" name="rviz" args="-d $(arg config)" required="$(arg required)" output="log"/>
</launch>
