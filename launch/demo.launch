<!-- The main job, headless: the simulated machine (machine_sim.launch) and sim_demo, which traces a
     circle at the printing speed through the winch driver, checks the certified FK against
     the plant's ground truth, prints a summary and ends the launch.
     roslaunch cdpr_printer demo.launch [speedup:=5] [laps:=1] -->
<launch>
  <arg name="speedup" default="5.0"/>
  <arg name="laps" default="1.0"/>
  <arg name="bus_path" default="$(optenv CDPR_SOCKET_DIR /tmp)/cdpr_demo_can.sock"/>
  <include file="$(find cdpr_printer)/launch/machine_sim.launch">
    <arg name="speedup" value="$(arg speedup)"/>
    <arg name="bus_path" value="$(arg bus_path)"/>
  </include>
  <node pkg="cdpr_printer" type="sim_demo" name="sim_demo" output="screen" required="true">
    <param name="laps" value="$(arg laps)"/>
  </node>
</launch>
