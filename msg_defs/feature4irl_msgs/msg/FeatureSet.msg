# Reward features chosen by the automated selection, with everything needed to rebuild phi(s).
# The spec is basis_json; the plain fields are a readable summary of it (docs/selection.md).
# header.stamp: time the selection finished.
std_msgs/Header header
# Content id: hex SHA-256 prefix of the canonical JSON spec; RewardWeights refer to it.
string id
# Gymnasium id (or a user label) of the task the demonstrations came from.
string env_id
# Size d of the state vector phi is evaluated on.
uint32 state_dim
# Names of the state entries (s0..s(d-1) unless the source named them).
string[] state_names
# Basis family of the candidates: "polynomial", "rbf", "fourier" or a "+"-joined mix.
string basis_kind
# Polynomial degree of the candidates (0 when no polynomial basis is used).
uint32 degree
# Whether a constant (degree-0) feature is among the candidates.
bool include_constant
# Normalisation applied before the basis: z = (s - norm_offset) / norm_scale, length state_dim.
float64[] norm_offset
# Normalisation scales, length state_dim (1 = raw state).
float64[] norm_scale
# The whole spec as JSON (FeatureSet.to_json, the text a FeatureSet file holds): the one source that
# rebuilds phi(s) exactly; every other field summarises it and must agree with it.
string basis_json
# Names of the selected features, in order of the reward weights.
string[] feature_names
# Candidate index of each selected feature.
uint32[] feature_indices
# F-statistic of each selected feature.
float64[] feature_scores
# Names of all candidate features.
string[] candidate_names
# F-statistic of every candidate; NaN where a candidate was excluded (for example zero variance).
float64[] candidate_scores
# Number of demonstration trajectories the ranking was computed from.
uint32 num_trajectories
# How k was chosen, for example "given:4" or "elbow".
string selection_rule
