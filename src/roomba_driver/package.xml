<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>roomba_driver</name>
  <version>0.1.0</version>
  <description>Drives an iRobot Roomba / Create 2 over (Bluetooth) serial with the Open Interface, safely.</description>
  <maintainer email="dev@dock-lspi.invalid">dock-lspi developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <!-- Parameter descriptors (through dock_ros.params) and message stamps. -->
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>dock_ros</exec_depend>
  <exec_depend>dock_task</exec_depend>
  <exec_depend>python3-serial</exec_depend>

  <!-- The tests drive dock_sim's virtual Roomba; the robot needs no dock_sim. -->
  <test_depend>dock_sim</test_depend>
  <test_depend>python3-numpy</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
