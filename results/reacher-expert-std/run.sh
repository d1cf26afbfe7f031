#!/bin/bash
# Reacher-v5 proposed cells with features scaled by their spread over the expert states
# (IrlConfig.feature_scaling = expert_std) instead of raw units; everything else as the grid of
# results/mujoco-2026-12-16/ (15 epochs × 2e4 PPO steps, stop at gap 0.05).
cd "$(dirname "$0")/../.." && exec nice -n 5 .venv/bin/feature4irl experiments --name reacher-expert-std \
    --tasks Reacher-v5 --methods proposed --seeds 0 1 2 --workers 2 --irl feature_scaling=expert_std
