<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>stretch_pref</name>
  <version>0.1.0</version>
  <description>Personalizing a Hello Robot Stretch 3 from natural-language feedback: OTPF clinical reasoning, decision-tree policies, a structural judge and a MuJoCo Stretch 3, as a ROS 2 Jazzy node graph.</description>
  <maintainer email="team@stretch-pref.invalid">stretch_pref team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
