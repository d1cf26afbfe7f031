#!/usr/bin/env bash
# The 2026-12-19 sample-efficiency probes (ours only, --no-gail), in the order they ran, 02:21-02:41 UTC,
# beside two Hopper-v5 transfer cells (load 2-4 on 2 cores). Each writes the JSON named by --out
# (every epoch's curve, the learner's settings, versions). G: the learner settings of GAIL's generator in
# benchmarks/peers/run_peers.py (PPO, 8 envs x 256 steps, batch 64, lr 4e-4, gamma 0.95, 5 epochs).
set -euo pipefail
cd "$(dirname "$0")/../.."
S=benchmarks/peers/sample_efficiency.py
O=results/peers-2026-12-19
G="n_envs=8 n_steps=256 batch_size=64 policy_learning_rate=4e-4 gamma=0.95 n_epochs=5 gae_lambda=0.95 net_arch=[64,64]"
# shellcheck disable=SC2086  # $G is a list of KEY=VALUE words
.venv/bin/python $S --tasks CartPole-v1 --seeds 0 --no-gail --ours-timesteps-per-epoch 4096 --ours-rollouts 5 --ours-learner $G --out $O/probe-genlike-cartpole.json
.venv/bin/python $S --tasks CartPole-v1 --seeds 0 1 2 --no-gail --ours-timesteps-per-epoch 4096 --ours-rollouts 5 --ours-learner $G --out $O/probe-genlike-cartpole-s012.json
.venv/bin/python $S --tasks CartPole-v1 --seeds 0 1 2 --no-gail --ours-timesteps-per-epoch 4096 --ours-rollouts 5 --out $O/probe-table-cartpole-s012.json
.venv/bin/python $S --tasks Acrobot-v1 --seeds 0 1 2 --no-gail --ours-timesteps-per-epoch 4096 --ours-rollouts 5 --ours-learner $G --out $O/probe-genlike-acrobot-s012.json
.venv/bin/python $S --tasks CartPole-v1 Acrobot-v1 --seeds 0 1 2 --no-gail --ours-timesteps-per-epoch 4096 --ours-mu-from training --ours-learner $G --out $O/probe-genlike-training-mu.json
.venv/bin/python $S --tasks CartPole-v1 Acrobot-v1 --seeds 0 1 2 --no-gail --ours-timesteps-per-epoch 4096 --ours-mu-from training --out $O/probe-table-training-mu.json
.venv/bin/python $S --tasks CartPole-v1 Acrobot-v1 --seeds 0 1 2 --no-gail --ours-timesteps-per-epoch 2048 --ours-mu-from training --ours-learner $G --out $O/probe-genlike-training-mu-2048.json
