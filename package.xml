<?xml version="1.0"?>
<package format="2">
  <name>cdpr_printer</name>
  <version>0.1.0</version>
  <description>
    Real-time controller of a 4-cable suspended cable-driven parallel robot that prints
    with glass powder: elastic-catenary kinematics with swivel pulleys, certified forward
    kinematics, CANopen winch driver, lidar localisation and a machine simulator.
  </description>
  <maintainer email="cdpr@example.org">cdpr_printer developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>std_srvs</depend>
  <depend>diagnostic_updater</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <depend>libyaml-dev</depend>
  <depend>boost</depend>
  <depend>nlopt</depend>
  <depend>nlohmann-json-dev</depend>
  <depend>libpcl-all-dev</depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>benchmark</test_depend>
</package>
