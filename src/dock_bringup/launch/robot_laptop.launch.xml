<!-- The off-board computer of a robot graph: perception and the learner. Run it on a laptop in
     the robot's ROS domain (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET) while robot_base.launch.xml
     runs on the robot.
     ros2 launch dock_bringup robot_laptop.launch.xml checkpoint_dir:=$HOME/dock_run -->
<launch>
  <arg name="namespace" default="" description="namespace of every node and topic"/>
  <arg name="use_sim_time" default="false" description="nodes on /clock (bag replay)"/>
  <arg name="params_file" default="$(find-pkg-share dock_bringup)/config/robot.yaml"
       description="parameter file of the nodes"/>
  <arg name="algorithm" default="lspi_plus" description="the learner (learner_node algorithm)"/>
  <arg name="seed" default="0" description="seed of the learner's exploration"/>
  <arg name="checkpoint_dir" default="" description="learner checkpoint folder; empty: none"/>
  <arg name="camera_forward_m" default="0.1" description="camera ahead of the robot's centre"/>
  <arg name="foxglove" default="false"
       description="also run foxglove_node, serving the graph to the Foxglove app"/>
  <arg name="foxglove_port" default="8765" description="foxglove_node's WebSocket port"/>
  <arg name="fastdds_profile" default="$(find-pkg-share dock_bringup)/config/fastdds.xml"
       description="Fast DDS profile (a shared-memory segment large enough for images)"/>
  <set-env name="FASTRTPS_DEFAULT_PROFILES_FILE" value="$(var fastdds_profile)"/>

  <node pkg="dock_perception" exec="perception_node" name="perception"
        namespace="$(var namespace)">
    <param from="$(var params_file)"/>
    <param name="camera_forward_m" value="$(var camera_forward_m)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
  </node>
  <node pkg="dock_learning" exec="learner_node" name="learner" namespace="$(var namespace)">
    <param from="$(var params_file)"/>
    <param name="algorithm" value="$(var algorithm)"/>
    <param name="seed" value="$(var seed)"/>
    <param name="checkpoint_dir" value="$(var checkpoint_dir)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
  </node>
  <node pkg="dock_viz" exec="foxglove_node" name="foxglove" namespace="$(var namespace)"
        if="$(var foxglove)">
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <param name="port" value="$(var foxglove_port)"/>
  </node>
</launch>
