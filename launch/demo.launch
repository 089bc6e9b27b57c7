<!-- The main job, headless: the whole printer on the simulated machine (sim.launch) prints
     the trajectory (default: one layer of config/trajectories/default.yaml); sim_score scores
     it against the simulator's ground truth, prints the summary and ends the launch.
     roslaunch cdpr_printer demo.launch [trajectory:=FILE] [layers:=1] [speedup:=5] [seed:=42]
                                        [record:=true bag:=PATH] -->
<launch>
  <arg name="trajectory" default="$(find cdpr_printer)/config/trajectories/default.yaml"/>
  <arg name="layers" default="1"/>
  <arg name="speedup" default="5.0"/>
  <arg name="seed" default="42"/>
  <!-- false: the drum radii stay at their initial value (the ablation of the radius estimator) -->
  <arg name="estimate_radius" default="true"/>
  <arg name="record" default="false"/>
  <arg name="bag" default="$(env PWD)/cdpr_main_job.bag"/>
  <arg name="min_self_intersections" default="2"/>
  <arg name="bus_path" default="$(optenv CDPR_SOCKET_DIR /tmp)/cdpr_demo_can.sock"/>
  <!-- The run fails when machine time has not advanced for stall_timeout wall seconds; a
       slower run on a busy computer goes on. wall_timeout (0: none) is a hard wall limit. -->
  <arg name="stall_timeout" default="120"/>
  <arg name="wall_timeout" default="0"/>
  <include file="$(find cdpr_printer)/launch/sim.launch">
    <arg name="trajectory" value="$(arg trajectory)"/>
    <arg name="layers" value="$(arg layers)"/>
    <arg name="speedup" value="$(arg speedup)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="estimate_radius" value="$(arg estimate_radius)"/>
    <arg name="record" value="$(arg record)"/>
    <arg name="bag" value="$(arg bag)"/>
    <arg name="bus_path" value="$(arg bus_path)"/>
    <arg name="min_self_intersections" value="$(arg min_self_intersections)"/>
  </include>
  <node pkg="cdpr_printer" type="sim_score" name="sim_score" output="screen" required="true">
    <param name="trajectory" value="$(arg trajectory)"/>
    <param name="min_self_intersections" value="$(arg min_self_intersections)"/>
    <param name="wall_timeout" value="$(arg wall_timeout)"/>
    <param name="stall_timeout" value="$(arg stall_timeout)"/>
    <param name="layers" value="$(arg layers)"/>
  </node>
</launch>
