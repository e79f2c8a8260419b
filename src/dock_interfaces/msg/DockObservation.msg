# What the robot knows of the docking station: the state (alpha, distance) of the paper's Table IV.
# Published by perception_node on dock/observation (estimated) and by sim_node on sim/ground_truth
# (true values). The header stamp is that of the camera image the values came from.

std_msgs/Header header

# False when no square was found in the image; alpha and distance are then meaningless (NaN).
bool visible

# True when the square touches the image border, so only part of it was seen.
bool partial

# Bearing of the square's centre from the robot's heading, radians, positive to the left (REP-103).
float32 alpha

# Distance from the robot's centre to the square, metres.
float32 distance
