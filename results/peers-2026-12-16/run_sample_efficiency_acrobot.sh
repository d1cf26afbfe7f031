#!/usr/bin/env bash
# Sample efficiency, ours against GAIL, on the shipped Acrobot-v1 bag (run from the repo root).
set -euo pipefail
R=results/peers-2026-12-16
nice -n 10 .venv/bin/python benchmarks/peers/sample_efficiency.py --tasks Acrobot-v1 --seeds 0 \
  --max-env-steps 200000 --eval-every 8192 --out $R/sample_efficiency-acrobot.json \
  2> $R/sample_efficiency-acrobot.stderr.txt | tee $R/sample_efficiency-acrobot.txt
