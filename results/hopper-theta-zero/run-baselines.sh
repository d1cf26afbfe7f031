#!/bin/bash
# The linear and random baselines of Hopper-v5 at the same θ₀ = 0, seed 0 (the table then holds the
# proposed cells of run.sh beside them: earlier cells with the same --irl join).
cd "$(dirname "$0")/../.." && exec nice -n 5 .venv/bin/feature4irl experiments --name hopper-theta-zero \
    --tasks Hopper-v5 --methods linear random --seeds 0 --workers 2 --irl theta_init=zero
