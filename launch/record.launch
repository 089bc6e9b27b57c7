<!-- rosbag record of the printer's topics: what the state came from (drives, drum sensors,
     lidar scans, light barrier), what the estimators and the controller made of it, what the
     attendants did on their web page, and tf.
     The rviz markers are not recorded: replay.launch draws them again from /cdpr/state.
     Included by sim.launch (one bag, plus /sim/truth) and exhibition.launch (split by hour).
       output: "-O FILE" (one bag) or "-o PREFIX" (date-stamped names)
       options: more rosbag record options (e.g. "split duration=1h") -->
<launch>
  <arg name="output"/>
  <arg name="options" default=""/>
  <arg name="extra_topics" default=""/>
  <node pkg="rosbag" type="record" name="record" output="screen"
        args="$(arg options) $(arg output)
              /cdpr/state /cdpr/lidar_pose /cdpr/lidar_candidates /cdpr/lidar_height
              /cdpr/fictive_height /cdpr/slack /cdpr/controller_status /cdpr/structure
              /winch/command /winch/state /drum/cable_accel /drum/imu /drum/valve/command
              /drum/valve_distance /drum/temperature /drum/humidity
              /lidar_north/scan /lidar_south/scan /lidar_vertical/scan /safety/light_barrier
              /tf /tf_static /diagnostics /cdpr/parameters /cdpr/attendant_actions
              $(arg extra_topics)"/>
  <!-- The controller's parameters and its trajectory file's text, latched on /cdpr/parameters:
       the bag alone then says which curve was printed (analyze_bags). -->
  <node pkg="cdpr_printer" type="parameter_recorder" name="parameter_recorder"/>
</launch>
