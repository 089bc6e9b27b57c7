<!-- The simulated machine alone on the virtual CAN bus: cdpr_can_hub (the bus), winch_sim (plant,
     drives, drum sensors, /clock) and winch_driver (the CANopen master), on simulated time.
     winch_sim advances one 10 ms step per SYNC and publishes /clock after it; the driver
     (paced on simulated time) sends the next SYNC at most `speedup` times faster than the
     wall clock and only once the drives, /clock, the kinematics state and the controller's
     commands have caught up, so a busy computer slows machine time down instead of firing
     its watchdogs.
     roslaunch cdpr_printer machine_sim.launch [speedup:=5] [bus_path:=/tmp/cdpr_sim.sock] -->
<launch>
  <arg name="speedup" default="1.0"/>
  <arg name="bus_path" default="/tmp/cdpr_sim_can.sock"/>
  <arg name="geometry" default="$(find cdpr_printer)/config/geometry/reference.yaml"/>
  <arg name="enable_on_start" default="false"/>
  <arg name="duration" default="0"/>
  <arg name="structure_file" default=""/>
  <arg name="seed" default="0"/>  <!-- 0: the sensors file's seed -->

  <param name="/use_sim_time" value="true"/>

  <node pkg="cdpr_printer" type="cdpr_can_hub" name="can_hub" required="true"
        args="--bus unix://$(arg bus_path)"/>
  <node pkg="cdpr_printer" type="winch_sim" name="winch_sim" output="screen" required="true">
    <param name="geometry" value="$(arg geometry)"/>
    <param name="bus" value="unix://$(arg bus_path)"/>
    <param name="speedup" value="$(arg speedup)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="structure_file" value="$(arg structure_file)"/>
    <param name="seed" value="$(arg seed)"/>
    <!-- The paced driver may hold a SYNC up to its pace_max_wait (2 s wall) for a lagging
         consumer: only a longer silence means the driver is gone and the machine runs on. -->
    <param name="free_run_after" value="5.0"/>
  </node>
  <node pkg="cdpr_printer" type="winch_driver" name="winch_driver" output="screen" required="true">
    <param name="config" value="$(find cdpr_printer)/config/winch_driver.yaml"/>
    <param name="geometry" value="$(arg geometry)"/>
    <param name="bus" value="unix://$(arg bus_path)"/>
    <param name="time_scale" value="$(arg speedup)"/>
    <param name="enable_on_start" value="$(arg enable_on_start)"/>
  </node>
</launch>
