# An action for the simulator, sent in lockstep: one Action per EnvState.
# header.stamp: time the action was chosen.
std_msgs/Header header
# Episode of the EnvState this action answers.
uint32 episode
# Step index of the EnvState this action answers (the simulator rejects stale episode/step pairs).
uint32 step
# Action values; a discrete action is one float holding the integer index.
float64[] data
