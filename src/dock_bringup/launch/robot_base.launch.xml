<!-- The robot's own computer: the camera, the Roomba driver and the robot's static frames
     (base_footprint -> base_link -> camera_link -> camera_optical_frame). Run it on the robot
     and robot_laptop.launch.xml on a laptop in the same ROS domain, or both with robot.launch.xml.
     ros2 launch dock_bringup robot_base.launch.xml port:=/dev/rfcomm0 -->
<launch>
  <arg name="namespace" default="" description="namespace of every node and topic"/>
  <arg name="use_sim_time" default="false" description="nodes on /clock (bag replay)"/>
  <arg name="params_file" default="$(find-pkg-share dock_bringup)/config/robot.yaml"
       description="parameter file of the nodes"/>
  <arg name="port" default="/dev/rfcomm0" description="the Roomba's serial device"/>
  <arg name="camera_source" default="/dev/video0" description="V4L2 device, file or URL"/>
  <arg name="camera_info_url" default=""
       description="camera_info YAML (file:// or package://) written by calibrate_camera"/>
  <!-- The camera's place on the robot: dock_task.robot.ROBOT, held equal by a test. -->
  <arg name="camera_forward_m" default="0.1" description="camera ahead of the robot's centre"/>
  <arg name="camera_height_m" default="0.25" description="camera above the floor"/>
  <arg name="fastdds_profile" default="$(find-pkg-share dock_bringup)/config/fastdds.xml"
       description="Fast DDS profile (a shared-memory segment large enough for images)"/>
  <set-env name="FASTRTPS_DEFAULT_PROFILES_FILE" value="$(var fastdds_profile)"/>

  <node pkg="dock_perception" exec="camera_node" name="camera" namespace="$(var namespace)">
    <param from="$(var params_file)"/>
    <param name="source" value="$(var camera_source)"/>
    <param name="camera_info_url" value="$(var camera_info_url)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
  </node>
  <node pkg="roomba_driver" exec="driver_node" name="driver" namespace="$(var namespace)">
    <param from="$(var params_file)"/>
    <param name="port" value="$(var port)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
  </node>
  <node pkg="tf2_ros" exec="static_transform_publisher" name="base_link_frame"
        namespace="$(var namespace)"
        args="--frame-id base_footprint --child-frame-id base_link"/>
  <node pkg="tf2_ros" exec="static_transform_publisher" name="camera_link_frame"
        namespace="$(var namespace)"
        args="--x $(var camera_forward_m) --z $(var camera_height_m) --frame-id base_link --child-frame-id camera_link"/>
  <node pkg="tf2_ros" exec="static_transform_publisher" name="camera_optical_frame"
        namespace="$(var namespace)"
        args="--roll -1.5707963267948966 --yaw -1.5707963267948966 --frame-id camera_link --child-frame-id camera_optical_frame"/>
</launch>
