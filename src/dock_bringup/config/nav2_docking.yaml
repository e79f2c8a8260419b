# An example of Nav2's docking server (opennav_docking) docking at this project's orange square,
# from perception_node's detected_dock_pose. Merge it into your Nav2 parameters; see
# docs/nav2_docking.md for the frames and why each value. Held to the square's pose convention
# by tests/test_nav2_docking.py.
docking_server:
  ros__parameters:
    fixed_frame: odom
    base_frame: base_link
    dock_plugins: ['orange_square']
    orange_square:
      plugin: opennav_docking::SimpleChargingDock
      use_external_detection_pose: true
      external_detection_timeout: 1.0
      # perception's square frame: x right, y down, z into the wall (in camera_optical_frame).
      # Nav2's dock frame: x into the dock (the robot's heading when docked), z up.
      external_detection_rotation_roll: 1.5707963267948966
      external_detection_rotation_pitch: -1.5707963267948966
      external_detection_rotation_yaw: 0.0
      # Docked is Table IV's goal distance, 0.18 m out of the wall (dock_task's goal_distance_m).
      external_detection_translation_x: -0.18
      external_detection_translation_y: 0.0
      docking_threshold: 0.05
      staging_x_offset: -0.7
      dock_direction: forward
      use_battery_status: false
    docks: ['wall_square']
    wall_square:
      type: orange_square
      frame: odom
      pose: [0.0, 0.0, 0.0]
