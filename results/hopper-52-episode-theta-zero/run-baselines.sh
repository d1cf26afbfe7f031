#!/bin/bash
# The baselines (linear, random, all) on the same 52-episode bag at θ₀ = 0, seed 0 (run.sh records the bag).
set -euo pipefail
cd "$(dirname "$0")/../.."
bags=${BAGS52:-/tmp/bags52}
[[ -f "$bags/manifest.json" ]] || { echo "run results/hopper-52-episode-theta-zero/run.sh first (it records $bags)" >&2; exit 1; }
FEATURE4IRL_SHIPPED_DIR="$bags" exec nice -n 5 .venv/bin/feature4irl experiments \
    --name hopper-52-episode-theta-zero --tasks Hopper-v5 --methods linear random all --seeds 0 --workers 2
