# One step of a trial as the learner took it, published by learner_node on dock/transition:
# the state it acted in, the action, the reward and the state that followed. A learning trial's
# transitions are exactly the samples the learner journals and learns from, so a bag of this
# topic teaches an offline learner what the online one learned.

# Stamp: the time of the observation that ended the transition (the ROS clock's).
std_msgs/Header header

uint32 trial
# Steps of this trial up to and including this one (counting from 1).
uint32 step
# False in evaluation trials (greedy, not learned from).
bool learning

# The state acted in: bearing (radians, positive to the left) and distance (metres).
float64 alpha
float64 distance
# 0 = turn left, 1 = turn right.
uint8 action
float64 reward
# The state that followed.
float64 next_alpha
float64 next_distance
# The task ended here (goal, missed, left the state space).
bool terminated
# The trial was cut off here (step limit): not an end of the task.
bool truncated
