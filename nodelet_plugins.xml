<!-- Each component builds its own nodelet library; see cmake/<component>.cmake. -->
<library path="lib/libpf_tracker_ardrone_nodelets">
  <class name="pf_tracker/ArdroneDriverNodelet" type="pf_tracker::ArdroneDriverNodelet" base_class_type="nodelet::Nodelet">
    <description>AR.Drone 2.0 driver: cmd_vel to AT commands over UDP, navdata to ROS (ardrone_autonomy interface).</description>
  </class>
</library>
<library path="lib/libpf_tracker_mocap_nodelets">
  <class name="pf_tracker/MocapNodelet" type="pf_tracker::MocapNodelet" base_class_type="nodelet::Nodelet">
    <description>Motion capture via tf2: filtered pose and velocity per body, staleness.</description>
  </class>
</library>
<library path="lib/libpf_tracker_map_nodelets">
  <class name="pf_tracker/ObstacleMapNodelet" type="pf_tracker::ObstacleMapNodelet" base_class_type="nodelet::Nodelet">
    <description>OctoMap + FCL obstacle map: nearest obstacles per drone.</description>
  </class>
</library>
<library path="lib/libpf_tracker_controller_nodelets">
  <class name="pf_tracker/ControllerNodelet" type="pf_tracker::ControllerNodelet" base_class_type="nodelet::Nodelet">
    <description>Potential-field controller and mission modes for one drone.</description>
  </class>
</library>
<library path="lib/libpf_tracker_fleet_nodelets">
  <class name="pf_tracker/FormationNodelet" type="pf_tracker::FormationNodelet" base_class_type="nodelet::Nodelet">
    <description>Formations around moving targets: slot assignment, per-drone slot references, slot markers, join/leave services.</description>
  </class>
</library>
<library path="lib/libpf_tracker_viz_nodelets">
  <class name="pf_tracker/VisualizationNodelet" type="pf_tracker::VisualizationNodelet" base_class_type="nodelet::Nodelet">
    <description>rviz scene: drones (hull, heading, label), targets, standoff circles, obstacle shapes, field vectors, trails.</description>
  </class>
</library>
