# Reward weights theta of r(s) = theta^T phi(s): on irl/reward_weights after one MaxEnt IRL epoch, on
# irl/learned_reward the reward a finished run hands on (IrlConfig.returned_reward).
# header.stamp: time the epoch (or the run) finished.
std_msgs/Header header
# Id of the FeatureSet phi comes from.
string feature_set_id
# Gymnasium id of the task.
string env_id
# Names of the features, one per weight, in the FeatureSet's order.
string[] feature_names
# Weights theta, one per feature.
float64[] weights
# IRL epoch that produced these weights (1-based; 0 = initial weights). On irl/learned_reward: the
# best-gap epoch (best_gap) or the last epoch of the mean (epoch_mean).
uint32 epoch
# Learning rate alpha used for the update that produced these weights.
float64 learning_rate
# Euclidean norm of the feature-expectation gap mu_e - mu_a of this epoch.
float64 gap_norm
# Scale the learner's reward is multiplied by (reward given to the policy = reward_scale * theta^T phi).
float64 reward_scale
