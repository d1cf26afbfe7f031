# Progress of a MaxEnt IRL run, published at every phase change and after every epoch.
# header.stamp: time of the report.
std_msgs/Header header
# Gymnasium id of the task.
string env_id
# Current epoch (1-based; 0 before the first).
uint32 epoch
# Number of epochs the run is configured for.
uint32 num_epochs
# Environment steps the learner has taken so far in this run (all epochs).
uint64 env_steps
# Mean true environment return of the current policy's rollouts.
float64 true_return_mean
# Standard deviation of that true return over the rollouts.
float64 true_return_std
# Mean learned return theta^T phi summed over the rollouts of the current policy.
float64 learned_return_mean
# Mean true return of the expert demonstrations, for comparison.
float64 expert_return_mean
# Norm of the feature-expectation gap mu_e - mu_a.
float64 gap_norm
# 2-D Wasserstein distance between expert and learner states; NaN when not computed.
float64 wasserstein
# Seconds since the run started.
float64 wall_s
# Human-readable phase: waiting_for_features, loading, training, rollouts, update, done, failed.
string phase
