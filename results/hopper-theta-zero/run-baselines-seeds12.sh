#!/bin/bash
# The linear and random baselines of Hopper-v5 at θ₀ = 0, seeds 1 and 2 (after run-baselines.sh).
cd "$(dirname "$0")/../.." && exec nice -n 5 .venv/bin/feature4irl experiments --name hopper-theta-zero \
    --tasks Hopper-v5 --methods linear random --seeds 1 2 --workers 2 --irl theta_init=zero
