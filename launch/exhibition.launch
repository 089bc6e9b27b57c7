<!-- The printer on the real machine. On this (the main) computer: winch_driver on the CAN
     bus (socketcan://can0, real time), the four estimators, the velocity controller, the
     visualizer, rviz and the recording (split every hour). On the drum computer (over wifi,
     through the <machine> below): the three RPLIDAR A1 (rplidar_ros) and the IMU driver,
     remapped to our topic names. Nothing moves unattended: the controller waits for a pose,
     and the wall localiser gives one only once the operator has confirmed a candidate
     (/cdpr/lidar_candidates) with B measured by the laser distance meter
     (/wall_localizer/confirm). The light barrier's driver must publish /safety/light_barrier
     (std_msgs/Bool, true = interrupted, >= 10 Hz): silent for 0.5 s, the controller stops.
     roslaunch cdpr_printer exhibition.launch [drum_address:=HOST] [drum_user:=USER]
         [drum_env_loader:=PATH] [lidar_north_port:=/dev/...] [lidar_south_port:=/dev/...]
         [lidar_vertical_port:=/dev/...] [lidars:=true|false] [imu:=true|false]
         [imu_pkg:=PKG imu_type:=EXE imu_topic:=TOPIC] [trajectory:=FILE] [layers:=N]
         [record:=true|false] [bag_prefix:=PATH] [rviz:=true|false]
         [web:=true|false] [web_bind:=ADDRESS] [web_port:=8080] [web_users:=FILE]
         [web_public:=false] [web_certificate:=CERT.pem web_key:=KEY.pem]
     The attendants' page (attendant_web) listens on 127.0.0.1 unless web_bind says otherwise
     (the gallery's network: web_bind:=0.0.0.0 with a certificate); a user is added to
     web_users by `rosrun cdpr_printer attendant_web add-user` (its help says how). -->
<launch>
  <arg name="geometry" default="$(find cdpr_printer)/config/geometry/reference.yaml"/>
  <arg name="trajectory" default="$(find cdpr_printer)/config/trajectories/default.yaml"/>
  <arg name="layers" default="0"/>            <!-- 0: the trajectory file's -->
  <arg name="can_bus" default="socketcan://can0"/>
  <arg name="rviz" default="true"/>
  <arg name="record" default="true"/>
  <!-- rosbag record -o: PREFIX_<date>_<n>.bag, a new file every hour. -->
  <arg name="bag_prefix" default="$(env HOME)/cdpr_exhibition"/>
  <arg name="split_duration" default="1h"/>

  <!-- The drum computer: ssh as drum_user (key-based), its ROS environment from
       drum_env_loader (a catkin devel/env.sh or an equivalent script). -->
  <arg name="drum_address" default="cdpr-drum"/>
  <arg name="drum_user" default="cdpr"/>
  <arg name="drum_env_loader" default="/home/cdpr/cdpr_ws/devel/env.sh"/>
  <arg name="drum_timeout" default="20"/>
  <!-- Drum-side drivers: off where they are not installed (e.g. to check this file). -->
  <arg name="lidars" default="true"/>
  <arg name="lidar_north_port" default="/dev/rplidar_north"/>
  <arg name="lidar_south_port" default="/dev/rplidar_south"/>
  <arg name="lidar_vertical_port" default="/dev/rplidar_vertical"/>
  <arg name="lidar_baudrate" default="115200"/>  <!-- RPLIDAR A1 -->
  <!-- Head rotation of the lidars as they publish their rays (rplidar_ros: clockwise). -->
  <arg name="lidar_clockwise" default="true"/>
  <arg name="imu" default="true"/>
  <arg name="imu_pkg" default="xsens_driver"/>
  <arg name="imu_type" default="mtnode.py"/>
  <arg name="imu_topic" default="imu/data"/>     <!-- what the driver publishes -->
  <arg name="imu_port" default="/dev/imu"/>

  <!-- The attendants' web page: HTTPS when a certificate is given; actions only after login. -->
  <arg name="web" default="true"/>
  <arg name="web_bind" default="127.0.0.1"/>
  <arg name="web_port" default="8080"/>
  <arg name="web_users" default="$(env HOME)/.cdpr/attendant_users"/>
  <arg name="web_public" default="false"/>
  <arg name="web_certificate" default=""/>
  <arg name="web_key" default=""/>

  <machine name="drum" address="$(arg drum_address)" user="$(arg drum_user)"
           env-loader="$(arg drum_env_loader)" timeout="$(arg drum_timeout)"/>

  <param name="/use_sim_time" value="false"/>

  <!-- The main computer: CANopen master of the four winch drives, at real time. -->
  <node pkg="cdpr_printer" type="winch_driver" name="winch_driver" output="screen" required="true">
    <param name="config" value="$(find cdpr_printer)/config/winch_driver.yaml"/>
    <param name="geometry" value="$(arg geometry)"/>
    <param name="bus" value="$(arg can_bus)"/>
    <param name="time_scale" value="1.0"/>
    <param name="enable_on_start" value="false"/>
  </node>

  <node pkg="cdpr_printer" type="wall_localizer" name="wall_localizer" output="screen" required="true">
    <param name="geometry" value="$(arg geometry)"/>
    <param name="unattended" value="false"/>
    <param name="clockwise" value="$(arg lidar_clockwise)"/>
  </node>
  <node pkg="cdpr_printer" type="height_estimator" name="height_estimator" output="screen" required="true">
    <param name="geometry" value="$(arg geometry)"/>
    <param name="clockwise" value="$(arg lidar_clockwise)"/>
    <param name="pcd_directory" value="$(arg bag_prefix)_structure"/>
  </node>
  <node pkg="cdpr_printer" type="slack_detector" name="slack_detector" output="screen" required="true">
    <param name="geometry" value="$(arg geometry)"/>
  </node>
  <node pkg="cdpr_printer" type="kinematics" name="kinematics" output="screen" required="true">
    <param name="geometry" value="$(arg geometry)"/>
  </node>
  <node pkg="cdpr_printer" type="velocity_controller" name="velocity_controller" output="screen" required="true">
    <param name="geometry" value="$(arg geometry)"/>
    <param name="trajectory" value="$(arg trajectory)"/>
    <param name="layers" value="$(arg layers)"/>
    <param name="time_scale" value="1.0"/>
    <!-- No refill service on the machine: the operator refills, then calls ~refilled. -->
    <param name="refill_service" value=""/>
  </node>

  <node pkg="cdpr_printer" type="visualizer" name="visualizer">
    <param name="geometry" value="$(arg geometry)"/>
    <param name="trajectory" value="$(arg trajectory)"/>
  </node>
  <group if="$(arg rviz)">
    <node pkg="rviz" type="rviz" name="rviz" args="-d $(find cdpr_printer)/config/cdpr.rviz"/>
  </group>
  <group if="$(arg web)">
    <node pkg="cdpr_printer" type="attendant_web" name="attendant_web" output="screen" respawn="true">
      <param name="bind" value="$(arg web_bind)"/>
      <param name="port" value="$(arg web_port)"/>
      <param name="users_file" value="$(arg web_users)"/>
      <param name="public_view" value="$(arg web_public)"/>
      <param name="certificate" value="$(arg web_certificate)"/>
      <param name="key" value="$(arg web_key)"/>
      <param name="geometry" value="$(arg geometry)"/>
      <param name="trajectory" value="$(arg trajectory)"/>
      <param name="action_log" value="$(arg bag_prefix)_attendant_actions.log"/>
    </node>
  </group>

  <!-- The drum computer. Frame ids are the drum sensor frames the visualizer broadcasts. -->
  <group if="$(arg lidars)">
    <node machine="drum" pkg="rplidar_ros" type="rplidarNode" name="lidar_north" output="screen" respawn="true">
      <param name="serial_port" value="$(arg lidar_north_port)"/>
      <param name="serial_baudrate" value="$(arg lidar_baudrate)"/>
      <param name="frame_id" value="lidar_north"/>
      <param name="angle_compensate" value="true"/>
      <remap from="scan" to="/lidar_north/scan"/>
    </node>
    <node machine="drum" pkg="rplidar_ros" type="rplidarNode" name="lidar_south" output="screen" respawn="true">
      <param name="serial_port" value="$(arg lidar_south_port)"/>
      <param name="serial_baudrate" value="$(arg lidar_baudrate)"/>
      <param name="frame_id" value="lidar_south"/>
      <param name="angle_compensate" value="true"/>
      <remap from="scan" to="/lidar_south/scan"/>
    </node>
    <node machine="drum" pkg="rplidar_ros" type="rplidarNode" name="lidar_vertical" output="screen" respawn="true">
      <param name="serial_port" value="$(arg lidar_vertical_port)"/>
      <param name="serial_baudrate" value="$(arg lidar_baudrate)"/>
      <param name="frame_id" value="lidar_vertical"/>
      <param name="angle_compensate" value="true"/>
      <remap from="scan" to="/lidar_vertical/scan"/>
    </node>
  </group>
  <group if="$(arg imu)">
    <node machine="drum" pkg="$(arg imu_pkg)" type="$(arg imu_type)" name="drum_imu" output="screen" respawn="true">
      <param name="device" value="$(arg imu_port)"/>
      <param name="frame_id" value="drum_imu"/>
      <remap from="$(arg imu_topic)" to="/drum/imu"/>
    </node>
  </group>

  <group if="$(arg record)">
    <include file="$(find cdpr_printer)/launch/record.launch">
      <arg name="output" value="-o $(arg bag_prefix)"/>
      <arg name="options" value="--split --duration=$(arg split_duration) --lz4"/>
    </include>
  </group>
</launch>
