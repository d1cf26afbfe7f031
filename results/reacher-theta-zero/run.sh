#!/bin/bash
# Reacher-v5 proposed cells with θ₀ = 0 (IrlConfig.theta_init = zero) instead of the table's U[-1, 1];
# everything else as the grid of results/mujoco-2026-12-16/ (15 epochs × 2e4 PPO steps, stop at gap 0.05).
cd "$(dirname "$0")/../.." && exec nice -n 5 .venv/bin/feature4irl experiments --name reacher-theta-zero \
    --tasks Reacher-v5 --methods proposed --seeds 0 1 2 --workers 2 --irl theta_init=zero
