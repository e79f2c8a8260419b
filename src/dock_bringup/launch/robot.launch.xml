<!-- The whole graph on a real Roomba, on one computer: robot_base (camera, driver, frames)
     and robot_laptop (perception, learner).
     ros2 launch dock_bringup robot.launch.xml port:=/dev/rfcomm0 camera_info_url:=file:///path/camera.yaml -->
<launch>
  <arg name="namespace" default="" description="namespace of every node and topic"/>
  <arg name="use_sim_time" default="false" description="nodes on /clock (bag replay)"/>
  <arg name="params_file" default="$(find-pkg-share dock_bringup)/config/robot.yaml"
       description="parameter file of the nodes"/>
  <arg name="algorithm" default="lspi_plus" description="the learner (learner_node algorithm)"/>
  <arg name="port" default="/dev/rfcomm0" description="the Roomba's serial device"/>
  <arg name="camera_source" default="/dev/video0" description="V4L2 device, file or URL"/>
  <arg name="camera_info_url" default=""
       description="camera_info YAML (file:// or package://) written by calibrate_camera"/>
  <arg name="checkpoint_dir" default="" description="learner checkpoint folder; empty: none"/>
  <arg name="seed" default="0" description="seed of the learner's exploration"/>

  <include file="$(find-pkg-share dock_bringup)/launch/robot_base.launch.xml"/>
  <include file="$(find-pkg-share dock_bringup)/launch/robot_laptop.launch.xml"/>
</launch>
