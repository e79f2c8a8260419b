"""The ROS wiring every dock-lspi node shares.

- `dock_ros.qos`: the QoS of the graph's topics, in one place (REP-2003 for sensor data;
  `dock/trial` reliable and transient-local, so a late joiner sees the trial in progress).
- `dock_ros.params`: declaring parameters with one typing policy (an integer given for a float
  parameter is accepted), ranges and allowed values in the descriptor, read-only values, and a
  refusal that names the parameter, the value and what is allowed.
- `dock_ros.run`: a node's `main()`: a bad configuration is one FATAL line and exit code 2; on
  Ctrl-C, SIGTERM, an exception or a shutdown request the node's `on_exit()` (a robot's stop)
  runs while the context can still publish.
"""
