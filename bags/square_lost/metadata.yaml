rosbag2_bagfile_information:
  compression_format: zstd
  compression_mode: message
  custom_data: null
  duration:
    nanoseconds: 11550000000
  files:
  - duration:
      nanoseconds: 11550000000
    message_count: 547
    path: square_lost.mcap
    starting_time:
      nanoseconds_since_epoch: 300000000
  message_count: 547
  relative_file_paths:
  - square_lost.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 300000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 58
    topic_metadata:
      name: /camera/image_raw
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Image
      type_description_hash: 
        RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47
  - message_count: 58
    topic_metadata:
      name: /camera/camera_info
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/CameraInfo
      type_description_hash: 
        RIHS01_b3dfd68ff46c9d56c80fd3bd4ed22c7a4ddce8c8348f2f59c299e73118e7e275
  - message_count: 58
    topic_metadata:
      name: /sim/ground_truth
      offered_qos_profiles: []
      serialization_format: cdr
      type: dock_interfaces/msg/DockObservation
      type_description_hash: 
        RIHS01_c88d68ca4fe6221d04c2093e85f01c71011a7d0916acfb56acfcd67204bbea41
  - message_count: 58
    topic_metadata:
      name: /dock/observation
      offered_qos_profiles: []
      serialization_format: cdr
      type: dock_interfaces/msg/DockObservation
      type_description_hash: 
        RIHS01_c88d68ca4fe6221d04c2093e85f01c71011a7d0916acfb56acfcd67204bbea41
  - message_count: 81
    topic_metadata:
      name: /cmd_vel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/Twist
      type_description_hash: 
        RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a
  - message_count: 2
    topic_metadata:
      name: /dock/trial
      offered_qos_profiles: []
      serialization_format: cdr
      type: dock_interfaces/msg/TrialEvent
      type_description_hash: 
        RIHS01_691a54cf266f59cb4e37bfd877c3fa829736c74622ae315d5d2cf853567fdfcb
  - message_count: 232
    topic_metadata:
      name: /clock
      offered_qos_profiles: []
      serialization_format: cdr
      type: rosgraph_msgs/msg/Clock
      type_description_hash: 
        RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
  version: 9
