<!-- The whole system in one command: motion capture -> obstacle map -> one controller + driver per
     drone (from the fleet YAML) -> AR.Drones, plus the fleet node (/fleet/set_mode) and, optionally,
     rviz with the control panel and a rosbag.
       roslaunch pf_tracker full_stack.launch                       # emulator, rviz
       roslaunch pf_tracker full_stack.launch headless:=true fleet:=$(rospack find pf_tracker)/config/fleet_two.yaml
       roslaunch pf_tracker full_stack.launch sim:=false fleet:=my_lab_fleet.yaml   # real drones
     With sim:=false only the simulated world is left out: the same mocap, map, controller and driver
     run, the drivers talk to each drone's real_ip (or ip), and mocap comes from your mocap driver's tf. -->
<launch>
  <arg name="sim" default="true"/>                 <!-- true: emulators, target_sim, mocap_sim -->
  <arg name="fleet" default="$(find pf_tracker)/config/fleet_one.yaml"/>   <!-- drones + bodies -->
  <arg name="map" default="$(find pf_tracker)/config/map_paper_lab.yaml"/> <!-- obstacle map config; none = no map -->
  <arg name="mapping" default=""/>                 <!-- paper | model: command mapping of every drone; "" = per drone from the fleet YAML -->
  <arg name="rviz" default="true"/>
  <arg name="headless" default="false"/>           <!-- true: never start a GUI (overrides rviz) -->
  <arg name="record" default="false"/>             <!-- rosbag of odom, obstacles, states, commands -->
  <arg name="record_prefix" default="$(env HOME)/pf_tracker"/>
  <arg name="command_latency" default="0.1"/>      <!-- sim: emulated command latency [s] -->
  <arg name="mocap_latency" default="0.005"/>      <!-- sim: simulated mocap latency [s] -->
  <arg name="targets_autostart" default="true"/>   <!-- sim: false = targets wait for /target_sim/control START -->
  <arg name="plant" default=""/>                   <!-- sim: emulated airframe/link dict, e.g. "{drag_per_s: 0.41}" (sim_world.launch) -->
  <arg name="mocap_faults" default=""/>             <!-- sim: YAML of mocap faults to inject; "" = none -->
  <arg name="mocap_faults_wait_for_start" default="false"/> <!-- sim: faults start on /mocap_fault_injector/start -->
  <arg name="output" default="log"/>

  <!-- one manager for mocap, map and every drone's controller and driver: the path from a mocap sample
       to the UDP datagram passes pointers, no copies, no timers -->
  <!-- respawned when it dies (kill -9, an exception no callback caught): its nodelets' loaders respawn
       and load again, and every drone in it lands (a restarted controller starts LANDED, a restarted
       driver's first REF is "land"); doc/readme/faults.md, "Process faults" -->
  <node pkg="nodelet" type="nodelet" name="pf_manager" args="manager" output="$(arg output)" respawn="true"
        respawn_delay="1.0">
    <param name="num_worker_threads" value="4"/>
  </node>

  <include if="$(arg sim)" file="$(find pf_tracker)/launch/sim_world.launch">
    <arg name="fleet" value="$(arg fleet)"/>
    <arg name="command_latency" value="$(arg command_latency)"/>
    <arg name="targets_autostart" value="$(arg targets_autostart)"/>
    <arg name="mocap_latency" value="$(arg mocap_latency)"/>
    <arg name="plant" value="$(arg plant)"/>
    <arg name="mocap_faults" value="$(arg mocap_faults)"/>
    <arg name="mocap_faults_wait_for_start" value="$(arg mocap_faults_wait_for_start)"/>
    <arg name="output" value="$(arg output)"/>
  </include>

  <include file="$(find pf_tracker)/launch/mocap.launch">
    <arg name="bodies_file" value="$(arg fleet)"/>
    <arg name="manager" value="/pf_manager"/>
  </include>

  <!-- the fleet node: starts drone.launch once per drone of the fleet YAML and the obstacle map for
       those drones (in /pf_manager), and offers /fleet/set_mode -->
  <!-- respawned when it dies: it launches every drone's part again, whose new nodes replace the old
       ones (same names), so every drone lands; a fleet YAML it refuses makes it exit and retry every 2 s
       with the same error in its log -->
  <node pkg="pf_tracker" type="fleet_manager.py" name="fleet" output="$(arg output)" respawn="true"
        respawn_delay="2.0">
    <param name="fleet_file" value="$(arg fleet)"/>
    <param name="sim" value="$(arg sim)"/>
    <param name="manager" value="/pf_manager"/>
    <param name="mapping" value="$(arg mapping)"/>
    <param name="map" value="$(arg map)"/>
    <param name="require_obstacles" value="$(eval map not in ('', 'none'))"/>
  </node>

  <group if="$(eval rviz and not headless)">
    <include file="$(find pf_tracker)/launch/rviz.launch"/>
  </group>

  <node if="$(arg record)" pkg="rosbag" type="record" name="record" output="$(arg output)"
        args="-o $(arg record_prefix) /tf /mocap/bodies -e '/.*/(odom|obstacles|cmd_vel|controller/state|ardrone/navdata)'"/>
</launch>
