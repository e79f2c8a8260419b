# The start or the end of one docking trial, published by learner_node on dock/trial.
# With reset:=teleport, sim_node puts the robot at a new random start whenever a trial ends.
# Reliable and transient-local (the last 10 events), so a late joiner sees the trial in progress.

uint8 OUTCOME_STARTED = 0
uint8 OUTCOME_DOCKED = 1
uint8 OUTCOME_LEFT_STATE_SPACE = 2
uint8 OUTCOME_TIMED_OUT = 3
# The trial was cut short from outside: observations stopped arriving or the learner shut down.
uint8 OUTCOME_INTERRUPTED = 4
# The robot arrived at the goal distance with the square off the goal's bearing.
uint8 OUTCOME_MISSED = 5
# The robot could not bring itself to a new start (the reset gave up); it stopped. See reason.
uint8 OUTCOME_RESET_FAILED = 6

# stamp: the stamp of the observation that started or ended the trial (the clock of the
# observations and of dock/transition); an event on a command tick (no fresh observation, a
# hazard, a reset giving up, a pause) carries learner_node's clock then.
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

# Why the trial or the reset ended, in words, where the outcome alone does not say (else empty).
string reason
