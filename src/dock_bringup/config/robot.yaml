# Parameters of the robot graphs (robot.launch.xml, robot_base.launch.xml,
# robot_laptop.launch.xml). Node names are the nodes' own, in any namespace.
/**/camera:
  ros__parameters:
    width: 640
    height: 480
    rate_hz: 30.0
/**/driver:
  ros__parameters:
    baud: 115200
    mode: safe
    cmd_timeout_s: 0.5
/**/perception:
  ros__parameters:
    estimator: geometric
    square_size_m: 0.2
/**/learner:
  ros__parameters:
    obs_timeout_s: 0.5
    eval_every: 5
    eval_trials: 10
