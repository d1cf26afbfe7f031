#!/usr/bin/env bash
# The run_peers.py --conditions contract on CartPole-v1 for AIRL, seed 0, retraining budget 5e4 (from the repo root).
set -euo pipefail
R=results/peers-2026-12-16
nice -n 15 .venv-peers/bin/python benchmarks/peers/run_peers.py --demos build/peers/CartPole-v1.npz \
  --method airl --seed 0 --conditions $R/cartpole-conditions.json --retrain-steps 50000 \
  --out $R/cartpole-airl-seed0.json | tee $R/cartpole-airl-seed0.txt
