<!-- The simulated graph through the robot's own driver: sim_node runs a virtual Roomba on a
     pseudo-terminal at serial_link, driver_node drives it with Open Interface bytes, and the
     camera is rendered from the virtual Roomba's pose. Real time.
     ros2 launch dock_bringup serial_sim.launch.xml serial_link:=/tmp/virtual_roomba -->
<launch>
  <arg name="namespace" default="" description="namespace of every node and topic"/>
  <arg name="use_sim_time" default="true" description="run perception and learner on /clock"/>
  <arg name="params_file" default="$(find-pkg-share dock_bringup)/config/sim.yaml"
       description="parameter file of the nodes"/>
  <arg name="algorithm" default="lspi_plus" description="the learner (learner_node algorithm)"/>
  <arg name="seed" default="0" description="seed of the sim's starts and noise and of the learner"/>
  <arg name="reset" default="teleport"
       description="teleport (the sim resets the robot) or drive (the learner drives it to a start)"/>
  <arg name="serial_link" default="/tmp/virtual_roomba"
       description="path of the virtual Roomba's serial port (driver_node's port)"/>
  <arg name="driver_port" default="$(var serial_link)"
       description="the port driver_node opens (the virtual Roomba's, or a relay in between)"/>
  <arg name="checkpoint_dir" default="" description="learner checkpoint folder; empty: none"/>
  <arg name="foxglove" default="false"
       description="also run foxglove_node, serving the graph to the Foxglove app"/>
  <arg name="foxglove_port" default="8765" description="foxglove_node's WebSocket port"/>
  <arg name="fastdds_profile" default="$(find-pkg-share dock_bringup)/config/fastdds.xml"
       description="Fast DDS profile (a shared-memory segment large enough for images)"/>
  <set-env name="FASTRTPS_DEFAULT_PROFILES_FILE" value="$(var fastdds_profile)"/>

  <node pkg="dock_sim" exec="sim_node" name="sim" namespace="$(var namespace)">
    <param from="$(var params_file)"/>
    <param name="robot" value="serial"/>
    <param name="serial_link" value="$(var serial_link)"/>
    <param name="seed" value="$(var seed)"/>
    <param name="reset" value="$(var reset)"/>
  </node>
  <node pkg="roomba_driver" exec="driver_node" name="driver" namespace="$(var namespace)">
    <param name="port" value="$(var driver_port)"/>
  </node>
  <node pkg="dock_perception" exec="perception_node" name="perception"
        namespace="$(var namespace)">
    <param from="$(var params_file)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
  </node>
  <node pkg="dock_learning" exec="learner_node" name="learner" namespace="$(var namespace)">
    <param from="$(var params_file)"/>
    <!-- The learner's reset follows the sim's: wait for a teleport, or drive. -->
    <param from="$(find-pkg-share dock_bringup)/config/reset_$(var reset).yaml"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <param name="algorithm" value="$(var algorithm)"/>
    <param name="seed" value="$(var seed)"/>
    <param name="checkpoint_dir" value="$(var checkpoint_dir)"/>
  </node>
  <node pkg="dock_viz" exec="foxglove_node" name="foxglove" namespace="$(var namespace)"
        if="$(var foxglove)">
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <param name="port" value="$(var foxglove_port)"/>
  </node>
</launch>
