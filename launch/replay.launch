<!-- Replays a recorded bag (sim.launch record:=true, demo.launch record:=true or
     exhibition.launch) on its own clock, with the visualizer drawing the machine again from
     the recorded /cdpr/state and /cdpr/controller_status, and rviz; no other node of the
     printer runs.
     roslaunch cdpr_printer replay.launch bag:=FILE[ FILE...] [rate:=1.0] [start:=0]
                                          [rviz:=true|false] [trajectory:=FILE] -->
<launch>
  <arg name="bag"/>                           <!-- one or more bags, space separated -->
  <arg name="rate" default="1.0"/>
  <arg name="start" default="0"/>             <!-- s into the bag -->
  <arg name="rviz" default="true"/>
  <arg name="geometry" default="$(find cdpr_printer)/config/geometry/reference.yaml"/>
  <arg name="trajectory" default="$(find cdpr_printer)/config/trajectories/default.yaml"/>

  <param name="/use_sim_time" value="true"/>

  <!-- Not required: rviz stays up at the end of the bag. Markers of bags that recorded them
       are moved aside: the visualizer draws them. -->
  <node pkg="rosbag" type="play" name="playbag" output="screen"
        args="--clock --rate=$(arg rate) --start=$(arg start) $(arg bag)">
    <remap from="/cdpr/markers" to="/cdpr/markers_recorded"/>
  </node>
  <node pkg="cdpr_printer" type="visualizer" name="visualizer">
    <param name="geometry" value="$(arg geometry)"/>
    <param name="trajectory" value="$(arg trajectory)"/>
  </node>
  <group if="$(arg rviz)">
    <node pkg="rviz" type="rviz" name="rviz" args="-d $(find cdpr_printer)/config/cdpr.rviz"/>
  </group>
</launch>
