<!-- One row of the fault campaign (scripts/fault_campaign.py, `make faults`; fault_*.test include it):
     the full stack with one drone following a target that walks a line at 1 m/s, a fault injected
     while it cruises at 1 m/s, the reaction measured from ground truth by scripts/fault_check.py and asserted against
     `expect`. Faults: mocap_faults (mocap_fault_injector, started by the trigger) and/or link_faults
     (ardrone_link_proxy between the driver and the emulator), both started by the same trigger. -->
<launch>
  <arg name="fault"/>                              <!-- row name (report file fault_<name>.json) -->
  <arg name="fleet" default="$(find pf_tracker)/config/faults/fleet_fault_one.yaml"/>
  <arg name="mocap_faults" default=""/>
  <arg name="link_faults" default=""/>             <!-- needs a fleet with driver_ip 127.0.0.61 -->
  <arg name="kill_node" default=""/>               <!-- a process fault: this node is sent kill_signal at the trigger -->
  <arg name="kill_signal" default="KILL"/>
  <arg name="abort_mode" default=""/>              <!-- a /fleet/set_mode request whose caller vanishes (the rviz panel closing) -->
  <arg name="trigger" default="$(eval 'mocap' if mocap_faults else ('link' if link_faults else ('process' if kill_node else ('panel_abort' if abort_mode else 'none'))))"/>
  <!-- the link proxy passes datagrams untouched until fault_check.py creates this file -->
  <arg name="link_start_file" default="$(optenv ROS_HOME /tmp)/link_faults_start_$(arg fault)"/>
  <arg name="expect" default="{}"/>
  <arg name="observe_s" default="9.0"/>
  <arg name="window_s" default="0.0"/>             <!-- the fault's duration, when it has one -->
  <arg name="report_dir" default="$(optenv PF_REPORT_DIR /tmp/pf_tracker_report)"/>

  <include file="$(find pf_tracker)/launch/full_stack.launch">
    <arg name="fleet" value="$(arg fleet)"/>
    <arg name="map" value="$(find pf_tracker)/config/scenarios/map_open.yaml"/>
    <arg name="rviz" value="false"/>
    <arg name="headless" value="true"/>
    <arg name="mocap_faults" value="$(arg mocap_faults)"/>
    <arg name="mocap_faults_wait_for_start" value="true"/>
    <arg name="targets_autostart" value="false"/>
  </include>
  <node if="$(eval link_faults != '')" pkg="pf_tracker" type="ardrone_link_proxy" name="ardrone_link_proxy"
        args="--listen 127.0.0.61 --drone 127.0.0.60 --faults $(arg link_faults) --start-file $(arg link_start_file)"
        output="log" required="true"/>

  <test test-name="fault_$(arg fault)" pkg="pf_tracker" type="fault_check.py" name="fault_check" time-limit="150">
    <param name="drone" value="drone_f"/>
    <param name="fault" value="$(arg fault)"/>
    <param name="trigger" value="$(arg trigger)"/>
    <param name="kill_node" value="$(arg kill_node)"/>
    <param name="kill_signal" value="$(arg kill_signal)"/>
    <param name="abort_mode" value="$(arg abort_mode)"/>
    <param name="link_start_file" value="$(arg link_start_file)"/>
    <param name="trigger_speed_mps" value="1.0"/>
    <param name="observe_s" value="$(arg observe_s)"/>
    <param name="window_s" value="$(arg window_s)"/>
    <param name="test" value="true"/>
    <param name="output_dir" value="$(arg report_dir)"/>
    <rosparam param="expect" subst_value="true">$(arg expect)</rosparam>
  </test>
</launch>
