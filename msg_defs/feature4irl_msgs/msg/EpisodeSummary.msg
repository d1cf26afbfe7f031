# Summary of one finished episode.
# header.stamp: time the episode ended.
std_msgs/Header header
# Gymnasium id of the task.
string env_id
# Episode index (same numbering as EnvState.episode).
uint32 episode
# Number of actions taken in the episode.
uint32 length
# Sum of the true environment rewards over the episode.
float64 true_return
# Sum of the learned rewards over the episode; NaN while no reward model is known.
float64 learned_return
# Seed the episode was reset with.
int64 reset_seed
# The episode ended in a terminal state.
bool terminated
# The episode was cut by a time limit.
bool truncated
