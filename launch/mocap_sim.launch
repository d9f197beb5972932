<!-- mocap_sim: the simulated motion-capture system. Observes /sim/<name>/truth of every body in
     bodies_file and publishes tf world -> <frame> with latency, noise and occlusions (seeded). -->
<launch>
  <arg name="bodies_file" default="$(find pf_tracker)/config/bodies_example.yaml"/>
  <arg name="world_frame" default="world"/>
  <arg name="rate" default="120"/>
  <arg name="latency" default="0.005"/>
  <arg name="position_noise" default="0.001"/>
  <arg name="orientation_noise_deg" default="0.1"/>
  <arg name="occlusion_rate" default="0.0"/>
  <arg name="seed" default="1"/>
  <arg name="tf_topic" default="/tf"/>  <!-- /mocap_raw/tf when a mocap_fault_injector sits behind it -->

  <node pkg="pf_tracker" type="mocap_sim" name="mocap_sim" output="screen">
    <remap from="/tf" to="$(arg tf_topic)"/>
    <param name="bodies_file" value="$(arg bodies_file)"/>
    <param name="world_frame" value="$(arg world_frame)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="latency" value="$(arg latency)"/>
    <param name="position_noise" value="$(arg position_noise)"/>
    <param name="orientation_noise_deg" value="$(arg orientation_noise_deg)"/>
    <param name="occlusion_rate" value="$(arg occlusion_rate)"/>
    <param name="seed" value="$(arg seed)"/>
  </node>
</launch>
