#!/bin/bash
# Hopper-v5 proposed at θ₀ = 0 on fresh seeds 3 and 4 (after seeds 0-2 of run.sh), as two jobs side by side;
# then results/hopper-fresh-seeds/run.sh gives the same seeds at the uniform θ₀ (the task table's until
# 2026-12-21) in each job.
cd "$(dirname "$0")/../.." || exit 1
for seed in 3 4; do
    nice -n 5 .venv/bin/feature4irl experiments --name hopper-theta-zero --tasks Hopper-v5 --methods proposed \
        --seeds "$seed" --workers 1 --irl theta_init=zero &
done
wait
