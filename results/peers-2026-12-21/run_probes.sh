#!/usr/bin/env bash
# 2026-12-21 probes, ours only (--no-gail), CartPole-v1 seeds 0-2: the same-learner setting of
# results/peers-2026-12-19/run_sample_efficiency_same_learner.sh (G, training μ, 4,096 steps/epoch)
# with one IRL-loop setting changed each, beside two Hopper-v5 transfer cells (2 cores).
set -euo pipefail
cd "$(dirname "$0")/../.."
S=benchmarks/peers/sample_efficiency.py
O=results/peers-2026-12-21
G="n_envs=8 n_steps=256 batch_size=64 policy_learning_rate=4e-4 gamma=0.95 n_epochs=5 gae_lambda=0.95 net_arch=[64,64]"
common=(--tasks CartPole-v1 --seeds 0 1 2 --no-gail --ours-timesteps-per-epoch 4096 --ours-mu-from training)
# shellcheck disable=SC2086  # $G is a list of KEY=VALUE words
.venv/bin/python $S "${common[@]}" --ours-learner $G --ours-irl theta_init=zero --out $O/probe-theta-zero.json
# shellcheck disable=SC2086
.venv/bin/python $S "${common[@]}" --ours-learner $G --ours-irl feature_scaling=expert_std --out $O/probe-expert-std.json
# shellcheck disable=SC2086
.venv/bin/python $S "${common[@]}" --ours-learner $G --ours-irl learning_rate=0.1 --out $O/probe-lr-0.1.json
