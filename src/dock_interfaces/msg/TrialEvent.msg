# The start or the end of one docking trial, published by learner_node on dock/trial.
# sim_node puts the robot at a new random start whenever a trial ends.

uint8 OUTCOME_STARTED = 0
uint8 OUTCOME_DOCKED = 1
uint8 OUTCOME_LEFT_STATE_SPACE = 2
uint8 OUTCOME_TIMED_OUT = 3
# The trial was cut short from outside: observations stopped arriving or the learner shut down.
uint8 OUTCOME_INTERRUPTED = 4

std_msgs/Header header

# Trial number, counting from 1; the start and end events of a trial carry the same number.
uint32 trial

# One of the OUTCOME_* constants above.
uint8 outcome

# Control steps taken so far in this trial (0 on start).
uint32 steps

# Sum of the rewards received in this trial.
float32 total_reward

# False for evaluation trials, run greedily without learning.
bool learning
