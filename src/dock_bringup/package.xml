<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>dock_bringup</name>
  <version>0.1.0</version>
  <description>Launch files and parameter files for every dock-lspi graph: the simulated graph, the serial-sim graph through driver_node and a virtual Roomba, the real robot, and the robot split over two machines.</description>
  <maintainer email="dev@dock-lspi.invalid">dock-lspi developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>launch_xml</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>dock_sim</exec_depend>
  <exec_depend>dock_perception</exec_depend>
  <exec_depend>dock_learning</exec_depend>
  <exec_depend>roomba_driver</exec_depend>
  <exec_depend>dock_viz</exec_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
