#!/usr/bin/env bash
# Seeds 6-11 of results/peers-2026-12-21/run_sample_efficiency_same_resolution.sh, the same settings
# (2026-12-22): CartPole-v1's ratio over seeds 0-5 (1.25) followed one GAIL seed, so six more seeds of
# both tasks, chosen before they ran and reported whatever they give.
set -euo pipefail
cd "$(dirname "$0")/../.."
G="n_envs=8 n_steps=256 batch_size=64 policy_learning_rate=4e-4 gamma=0.95 n_epochs=5 gae_lambda=0.95 net_arch=[64,64]"
# shellcheck disable=SC2086
.venv/bin/python benchmarks/peers/sample_efficiency.py --tasks CartPole-v1 Acrobot-v1 --seeds 6 7 8 9 10 11 \
    --eval-every 4096 --ours-timesteps-per-epoch 4096 --ours-mu-from training --ours-learner $G \
    --ours-irl theta_init=zero \
    --out results/peers-2026-12-22/sample_efficiency-seeds-6-11.json \
    > results/peers-2026-12-22/sample_efficiency-seeds-6-11.log 2>&1
