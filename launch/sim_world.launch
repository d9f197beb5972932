<!-- The simulated world, replacing only what is outside the pipeline: emulated AR.Drones speaking the
     real protocol on 127.0.0.N, targets moving along their trajectories, and a simulated motion-capture
     system observing every body's ground truth (/sim/<name>/truth) and publishing it as tf.
     Everything is read from ONE fleet/scenario YAML: `drones` (the emulator's list: name, ip, x, y, z,
     yaw) and `bodies` (mocap bodies; target_sim moves those with a `trajectory`).
       roslaunch pf_tracker sim_world.launch fleet:=$(rospack find pf_tracker)/config/fleet_one.yaml -->
<launch>
  <arg name="fleet" default="$(find pf_tracker)/config/fleet_one.yaml"/>
  <arg name="command_latency" default="0.1"/>   <!-- emulated AR.Drone command latency [s] -->
  <arg name="battery_start" default="100"/>     <!-- [%] -->
  <arg name="mocap_rate" default="120"/>        <!-- simulated mocap rate [Hz] -->
  <arg name="mocap_latency" default="0.005"/>   <!-- simulated mocap latency [s] -->
  <arg name="mocap_noise" default="0.001"/>     <!-- position noise std [m] -->
  <arg name="targets_autostart" default="true"/> <!-- false: targets wait for /target_sim/control START -->
  <!-- the emulated airframe and link, a YAML dict applied to every drone after the fleet YAML's `plant`
       and drones[i].plant, e.g. plant:="{drag_per_s: 0.41, latency_jitter_s: 0.05, trim_roll_deg: 1}"
       (keys and units: doc/readme/ardrone.md, "The emulated plant"); "" = as the YAML says -->
  <arg name="plant" default=""/>
  <arg name="mocap_faults" default=""/>         <!-- YAML of mocap faults (mocap_fault_injector); "" = none -->
  <arg name="mocap_faults_wait_for_start" default="false"/> <!-- true: faults start on ~start (a test's trigger) -->
  <arg name="output" default="log"/>
  <arg name="faulty_mocap" value="$(eval mocap_faults != '')"/>

  <node pkg="pf_tracker" type="ardrone_emulator" name="ardrone_emulator" output="$(arg output)" required="true">
    <!-- the file's `drones` list becomes ~drones (extra keys such as target/mapping are ignored) -->
    <rosparam command="load" file="$(arg fleet)"/>
    <param name="command_latency" value="$(arg command_latency)" type="double"/>
    <param name="battery_start" value="$(arg battery_start)" type="double"/>
    <rosparam if="$(eval arg('plant') != '')" param="plant_override" subst_value="true">$(arg plant)</rosparam>
  </node>

  <include file="$(find pf_tracker)/launch/target_sim.launch">
    <arg name="bodies_file" value="$(arg fleet)"/>
    <arg name="autostart" value="$(arg targets_autostart)"/>
  </include>

  <include file="$(find pf_tracker)/launch/mocap_sim.launch">
    <arg name="bodies_file" value="$(arg fleet)"/>
    <arg name="rate" value="$(arg mocap_rate)"/>
    <arg name="latency" value="$(arg mocap_latency)"/>
    <arg name="position_noise" value="$(arg mocap_noise)"/>
    <arg name="tf_topic" value="$(eval '/mocap_raw/tf' if faulty_mocap else '/tf')"/>
  </include>

  <!-- faults on purpose between the simulated mocap and the MocapNodelet (doc/readme/faults.md) -->
  <node if="$(arg faulty_mocap)" pkg="pf_tracker" type="mocap_fault_injector" name="mocap_fault_injector"
        output="$(arg output)" required="true">
    <param name="faults_file" value="$(arg mocap_faults)"/>
    <param name="wait_for_start" value="$(arg mocap_faults_wait_for_start)"/>
    <param name="input" value="/mocap_raw/tf"/>
    <param name="output" value="/tf"/>
  </node>
</launch>
