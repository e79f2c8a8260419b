# reset:=teleport in sim.launch.xml and serial_sim.launch.xml: the sim puts the robot at a new
# start after each trial, and the learner waits for it (restart_delay_s).
/**/learner:
  ros__parameters:
    reset: wait
