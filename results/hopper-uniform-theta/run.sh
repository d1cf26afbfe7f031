#!/bin/bash
# The Hopper-v5 row of results/mujoco-2026-12-16/ at θ₀ ~ U[-1, 1], the task table's start until 2026-12-21
# (cells moved here from that grid when the table took θ₀ = 0). Every cell is cached: this rebuilds the table.
cd "$(dirname "$0")/../.." && exec nice -n 5 .venv/bin/feature4irl experiments --name hopper-uniform-theta \
    --tasks Hopper-v5 --methods proposed linear random all --seeds 0 1 2 --workers 2 --irl theta_init=uniform
