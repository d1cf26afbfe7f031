#!/usr/bin/env bash
# The run_peers.py --conditions contract on CartPole-v1, BC and GAIL, seed 0 (run from the repo root).
set -euo pipefail
R=results/peers-2026-12-16
mkdir -p build/peers
.venv/bin/feature4irl bag export --format imitation --out build/peers/CartPole-v1.npz bags/CartPole-v1
for method in bc gail; do
  nice -n 10 .venv-peers/bin/python benchmarks/peers/run_peers.py --demos build/peers/CartPole-v1.npz \
    --method $method --seed 0 --conditions $R/cartpole-conditions.json --retrain-steps 0 \
    --out $R/cartpole-$method-seed0.json | tee $R/cartpole-$method-seed0.txt
done
