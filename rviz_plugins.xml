<library path="lib/libpf_tracker_rviz">
  <class name="pf_tracker/ControlPanel" type="pf_tracker::ControlPanel" base_class_type="rviz::Panel">
    <description>pf_tracker control: per-drone mode, battery, link, clearance; Takeoff, Track, Hover, Land, Emergency/Reset.</description>
  </class>
</library>
