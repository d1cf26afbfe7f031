# One state of a simulated task, published after every reset and after every step.
# header.stamp: time the state was produced (ROS time of the publishing node); frame_id is unused.
std_msgs/Header header
# Gymnasium id of the task, for example "CartPole-v1".
string env_id
# Episode index since the simulator started, 0-based.
uint32 episode
# Step index within the episode: 0 is the state right after reset, t the state after the t-th action.
uint32 step
# Observation s_t, length = observation size of the task (units of the task).
float64[] observation
# Action a_(t-1) that led to this state; empty at step 0. Discrete actions are sent as one float.
float64[] action
# True reward the environment returned for a_(t-1); 0 at step 0.
float64 reward
# Learned reward theta^T phi(s_t) under the newest RewardWeights by stamp of irl/reward_weights and
# irl/learned_reward (the latter on a tie); NaN while no reward model is known.
float64 learned_reward
# Id of the FeatureSet the learned reward was computed with; empty while none is known.
string feature_set_id
# Seed the episode was reset with (meaningful at every step of the episode).
int64 reset_seed
# The episode ended in a terminal state (gymnasium "terminated").
bool terminated
# The episode was cut by a time limit or similar (gymnasium "truncated").
bool truncated
