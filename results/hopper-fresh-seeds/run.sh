#!/bin/bash
# Hopper-v5 proposed at θ₀ ~ U[-1, 1] on fresh seeds 3 and 4, two jobs side by side: the baseline of
# results/hopper-theta-zero/run-fresh-seeds.sh. Same bag and budget as results/mujoco-2026-12-16/. The task
# table's start was U[-1, 1] until 2026-12-21 and is θ₀ = 0 since, hence --irl theta_init=uniform.
cd "$(dirname "$0")/../.." || exit 1
for seed in 3 4; do
    nice -n 5 .venv/bin/feature4irl experiments --name hopper-fresh-seeds --tasks Hopper-v5 --methods proposed \
        --seeds "$seed" --workers 1 --irl theta_init=uniform &
done
wait
