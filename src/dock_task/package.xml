<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dock_task</name>
  <version>0.1.0</version>
  <description>The docking task of the paper's Table IV, defined once: state bounds, goal, rewards, outcomes, grids, the search behaviour, start distributions and the robot's geometry. Pure Python, no rclpy.</description>
  <maintainer email="dev@dock-lspi.invalid">dock-lspi developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
