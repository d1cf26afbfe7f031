#!/usr/bin/env bash
# Pendulum-v1, seed 0, cap 2e5 env steps per side (run 2026-12-16 ~21:10 UTC, machine otherwise idle).
set -euo pipefail
R=results/peers-2026-12-16
.venv/bin/python benchmarks/peers/sample_efficiency.py --tasks Pendulum-v1 --seeds 0 \
  --max-env-steps 200000 --eval-every 8192 --out $R/sample_efficiency-pendulum.json \
  2> $R/sample_efficiency-pendulum.stderr.txt | tee $R/sample_efficiency-pendulum.txt
