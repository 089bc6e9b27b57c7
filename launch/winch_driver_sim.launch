<!-- The winch driver on the virtual CAN bus with four simulated drives:
     cdpr_can_hub (the bus), cdpr_drive_sim (drives 1-4), winch_driver.
     roslaunch cdpr_printer winch_driver_sim.launch [bus_path:=/tmp/cdpr_can.sock] -->
<launch>
  <arg name="bus_path" default="/tmp/cdpr_can.sock"/>
  <arg name="nodes" default="1,2,3,4"/>
  <arg name="geometry" default="$(find cdpr_printer)/config/geometry/reference.yaml"/>
  <arg name="enable_on_start" default="false"/>

  <node pkg="cdpr_printer" type="cdpr_can_hub" name="can_hub" required="true"
        args="--bus unix://$(arg bus_path)"/>
  <node pkg="cdpr_printer" type="cdpr_drive_sim" name="drive_sim" required="true"
        args="--bus unix://$(arg bus_path) --nodes $(arg nodes) --config $(arg geometry)"/>
  <node pkg="cdpr_printer" type="winch_driver" name="winch_driver" output="screen" required="true">
    <param name="config" value="$(find cdpr_printer)/config/winch_driver.yaml"/>
    <param name="geometry" value="$(arg geometry)"/>
    <param name="bus" value="unix://$(arg bus_path)"/>
    <param name="enable_on_start" value="$(arg enable_on_start)"/>
  </node>
</launch>
