<!-- MocapNodelet: tf2 (world -> <body frame>) or PoseStamped -> /<body>/odom + /mocap/bodies.
     Works unchanged with a real mocap driver (vrpn_client_ros, mocap_optitrack, vicon_bridge) or mocap_sim.
     manager: name of an existing nodelet manager to load into (zero-copy with the other nodelets);
     empty = start a standalone manager for it. -->
<launch>
  <arg name="bodies_file" default="$(find pf_tracker)/config/bodies_example.yaml"/>
  <arg name="world_frame" default="world"/>
  <arg name="manager" default=""/>
  <arg name="stale_after" default="0.15"/>
  <arg name="jump_gate" default="0.2"/>
  <arg name="min_samples" default="10"/>

  <arg name="standalone" value="$(eval manager == '')"/>
  <arg name="manager_name" value="$(eval 'mocap_manager' if manager == '' else manager)"/>
  <node if="$(arg standalone)" pkg="nodelet" type="nodelet" name="mocap_manager" args="manager" output="screen"/>
  <!-- respawned: a new MocapNodelet starts with empty filters (stale until min_samples), nothing old -->
  <node pkg="nodelet" type="nodelet" name="mocap" args="load pf_tracker/MocapNodelet $(arg manager_name)"
        output="screen" respawn="true" respawn_delay="1.0">
    <param name="bodies_file" value="$(arg bodies_file)"/>
    <param name="world_frame" value="$(arg world_frame)"/>
    <param name="stale_after" value="$(arg stale_after)"/>
    <param name="jump_gate" value="$(arg jump_gate)"/>
    <param name="min_samples" value="$(arg min_samples)"/>
  </node>
</launch>
