<!-- The whole printer on the simulated machine: the virtual CAN bus, winch_sim (plant, four
     simulated CiA 402 drives, drum sensors, /clock), winch_driver, the four estimators
     (wall_localizer, height_estimator, slack_detector, kinematics), the velocity controller and
     the visualizer, on simulated time `speedup` times faster than the wall clock.
     roslaunch cdpr_printer sim.launch [trajectory:=FILE] [layers:=N] [speedup:=5] [seed:=42]
                                       [rviz:=true|false] [record:=true bag:=PATH]
                                       [web:=true [web_port:=8080] [web_users:=FILE] [web_public:=true]] -->
<launch>
  <arg name="trajectory" default="$(find cdpr_printer)/config/trajectories/default.yaml"/>
  <arg name="layers" default="0"/>            <!-- 0: the trajectory file's -->
  <arg name="speedup" default="1.0"/>
  <arg name="seed" default="42"/>
  <!-- false: the drum radii stay at their initial value (the ablation of the radius estimator) -->
  <arg name="estimate_radius" default="true"/>
  <arg name="rviz" default="false"/>
  <arg name="record" default="false"/>
  <arg name="bag" default="$(env PWD)/cdpr_sim.bag"/>
  <arg name="geometry" default="$(find cdpr_printer)/config/geometry/reference.yaml"/>
  <!-- The attendants' page on 127.0.0.1 (see exhibition.launch); in simulation the view is
       public by default, the actions still need a user of web_users ("": attendant_users in
       the ROS home directory; the log likewise attendant_actions.log). -->
  <arg name="web" default="false"/>
  <arg name="web_port" default="8080"/>
  <arg name="web_users" default=""/>
  <arg name="web_public" default="true"/>
  <arg name="web_action_log" default=""/>
  <arg name="bus_path" default="$(optenv CDPR_SOCKET_DIR /tmp)/cdpr_sim_can.sock"/>
  <arg name="min_self_intersections" default="2"/>
  <!-- false: the launch goes on without the controller (a test kills it). -->
  <arg name="controller_required" default="true"/>
  <!-- The operator's laser distance meter reading of B at start (the simulator's start pose
       plus a 2 mm error); the wall localiser takes the candidate nearest to it. -->
  <arg name="measured_x" default="0.002"/>
  <arg name="measured_y" default="0.298"/>

  <include file="$(find cdpr_printer)/launch/machine_sim.launch">
    <arg name="speedup" value="$(arg speedup)"/>
    <arg name="bus_path" value="$(arg bus_path)"/>
    <arg name="geometry" value="$(arg geometry)"/>
    <arg name="seed" value="$(arg seed)"/>
  </include>

  <node pkg="cdpr_printer" type="wall_localizer" name="wall_localizer" output="screen" required="true">
    <param name="geometry" value="$(arg geometry)"/>
    <param name="unattended" value="true"/>
    <param name="unattended_x" value="$(arg measured_x)"/>
    <param name="unattended_y" value="$(arg measured_y)"/>
  </node>
  <node pkg="cdpr_printer" type="height_estimator" name="height_estimator" output="screen" required="true">
    <param name="geometry" value="$(arg geometry)"/>
  </node>
  <node pkg="cdpr_printer" type="slack_detector" name="slack_detector" output="screen" required="true">
    <param name="geometry" value="$(arg geometry)"/>
  </node>
  <node pkg="cdpr_printer" type="kinematics" name="kinematics" output="screen" required="true">
    <param name="geometry" value="$(arg geometry)"/>
    <param name="estimate_radius" value="$(arg estimate_radius)"/>
  </node>
  <node pkg="cdpr_printer" type="velocity_controller" name="velocity_controller" output="screen"
        required="$(arg controller_required)">
    <param name="geometry" value="$(arg geometry)"/>
    <param name="trajectory" value="$(arg trajectory)"/>
    <param name="min_self_intersections" value="$(arg min_self_intersections)"/>
    <param name="layers" value="$(arg layers)"/>
    <param name="refill_service" value="/sim/refill"/>
    <param name="time_scale" value="$(arg speedup)"/>
  </node>

  <node pkg="cdpr_printer" type="visualizer" name="visualizer">
    <param name="geometry" value="$(arg geometry)"/>
    <param name="trajectory" value="$(arg trajectory)"/>
  </node>
  <group if="$(arg rviz)">
    <node pkg="rviz" type="rviz" name="rviz" args="-d $(find cdpr_printer)/config/cdpr.rviz"/>
  </group>
  <group if="$(arg web)">
    <node pkg="cdpr_printer" type="attendant_web" name="attendant_web" output="screen" required="true">
      <param name="bind" value="127.0.0.1"/>
      <param name="port" value="$(arg web_port)"/>
      <param name="users_file" value="$(arg web_users)"/>
      <param name="public_view" value="$(arg web_public)"/>
      <param name="geometry" value="$(arg geometry)"/>
      <param name="trajectory" value="$(arg trajectory)"/>
      <param name="action_log" value="$(arg web_action_log)"/>
    </node>
  </group>
  <group if="$(arg record)">
    <include file="$(find cdpr_printer)/launch/record.launch">
      <arg name="output" value="-O $(arg bag)"/>
      <arg name="extra_topics" value="/sim/truth"/>
    </include>
  </group>
</launch>
