<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dock_ros</name>
  <version>0.1.0</version>
  <description>The ROS wiring every dock-lspi node shares: QoS profiles, parameter declaration with one typing policy and clear refusals, and a main() that stops the robot before it exits.</description>
  <maintainer email="dev@dock-lspi.invalid">dock-lspi developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <!-- dock_ros.tf broadcasts through tf2_ros where installed, else publishes tf2_msgs. -->
  <exec_depend>tf2_ros_py</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
