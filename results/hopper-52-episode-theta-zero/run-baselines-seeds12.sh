#!/bin/bash
# The baselines (linear, random, all) on the shipped 52-episode bag at θ₀ = 0, seeds 1-2 (seed 0: run-baselines.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
exec nice -n 5 .venv/bin/feature4irl experiments \
    --name hopper-52-episode-theta-zero --tasks Hopper-v5 --methods linear random all --seeds 1 2 --workers 2
