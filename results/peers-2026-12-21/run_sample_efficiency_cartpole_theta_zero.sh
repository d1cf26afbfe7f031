#!/usr/bin/env bash
# CartPole-v1, ours and GAIL side by side in one run, seeds 0-2 (2026-12-21): ours on GAIL's generator
# settings (G), feature expectations from its training episodes, 4,096 learner steps per IRL epoch,
# and θ starting at zero (Acrobot-v1's task-table setting) instead of U[-1, 1].
set -euo pipefail
cd "$(dirname "$0")/../.."
G="n_envs=8 n_steps=256 batch_size=64 policy_learning_rate=4e-4 gamma=0.95 n_epochs=5 gae_lambda=0.95 net_arch=[64,64]"
# shellcheck disable=SC2086
.venv/bin/python benchmarks/peers/sample_efficiency.py --tasks CartPole-v1 --seeds 0 1 2 \
    --ours-timesteps-per-epoch 4096 --ours-mu-from training --ours-learner $G --ours-irl theta_init=zero \
    --out results/peers-2026-12-21/sample_efficiency-cartpole-theta-zero.json \
    > results/peers-2026-12-21/sample_efficiency-cartpole-theta-zero.log 2>&1
