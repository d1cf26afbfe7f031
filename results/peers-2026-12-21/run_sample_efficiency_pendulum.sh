#!/usr/bin/env bash
# Pendulum-v1, ours and GAIL side by side in one run, seeds 0-2, ours on the task table's SAC learner
# with its feature expectations from its training episodes (2026-12-21). GAIL's generator settings (G)
# are PPO's and do not apply to SAC.
set -euo pipefail
cd "$(dirname "$0")/../.."
.venv/bin/python benchmarks/peers/sample_efficiency.py --tasks Pendulum-v1 --seeds 0 1 2 --ours-mu-from training \
    --out results/peers-2026-12-21/sample_efficiency-pendulum-training-mu.json \
    > results/peers-2026-12-21/sample_efficiency-pendulum-training-mu.log 2>&1
