<!-- target_sim: moves the bodies of bodies_file that have a `trajectory` and publishes their
     /sim/<name>/truth. Control: rosservice call /target_sim/control "{command: 1, name: ''}" (0 start,
     1 pause, 2 reset). In rviz add an InteractiveMarkers display on /target_sim/update to drag bodies. -->
<launch>
  <arg name="bodies_file" default="$(find pf_tracker)/config/bodies_example.yaml"/>
  <arg name="world_frame" default="world"/>
  <arg name="rate" default="200"/>
  <arg name="autostart" default="true"/>

  <node pkg="pf_tracker" type="target_sim" name="target_sim" output="screen">
    <param name="bodies_file" value="$(arg bodies_file)"/>
    <param name="world_frame" value="$(arg world_frame)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="autostart" value="$(arg autostart)"/>
  </node>
</launch>
