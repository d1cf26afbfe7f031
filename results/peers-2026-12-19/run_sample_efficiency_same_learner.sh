#!/usr/bin/env bash
# Ours and GAIL side by side in one run, ours on GAIL's generator settings (G) with its feature
# expectations from its training episodes and 4,096 learner steps per IRL epoch (2026-12-19).
set -euo pipefail
cd "$(dirname "$0")/../.."
G="n_envs=8 n_steps=256 batch_size=64 policy_learning_rate=4e-4 gamma=0.95 n_epochs=5 gae_lambda=0.95 net_arch=[64,64]"
# shellcheck disable=SC2086
.venv/bin/python benchmarks/peers/sample_efficiency.py --tasks CartPole-v1 Acrobot-v1 --seeds 0 1 2 \
    --ours-timesteps-per-epoch 4096 --ours-mu-from training --ours-learner $G \
    --out results/peers-2026-12-19/sample_efficiency-same-learner.json \
    > results/peers-2026-12-19/sample_efficiency-same-learner.log 2>&1
