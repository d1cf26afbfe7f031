#!/bin/bash
# ours with smaller IRL epochs (5,120 learner steps, 5 feature-expectation rollouts) against GAIL, CartPole-v1 seed 0
cd "$(dirname "$0")/../.."
.venv/bin/python benchmarks/peers/sample_efficiency.py --tasks CartPole-v1 --seeds 0 --max-env-steps 200000 \
  --ours-timesteps-per-epoch 5120 --ours-rollouts 5 --out results/peers-2026-12-18/sample_efficiency-small-epochs.json
