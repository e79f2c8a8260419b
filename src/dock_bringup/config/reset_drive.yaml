# reset:=drive in sim.launch.xml and serial_sim.launch.xml: the sim never moves the robot
# between trials, so the learner drives it to a new start itself (dock_learning.reset).
/**/learner:
  ros__parameters:
    reset: drive
