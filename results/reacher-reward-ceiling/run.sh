#!/bin/bash
# Reacher-v5: fresh learners (the task table's irl PPO, 3e5 env steps = the grid's 15 × 2e4) on fixed rewards:
# the true reward, two hand-written quadratic rewards -w (dx^2 + dy^2) - |a|^2 over the fingertip offset
# (s8, s9), and the rewards the grid's proposed cells learned (seeds 0-2). Output: bench.txt beside this file.
cd "$(dirname "$0")/../.." || exit 1
cells=results/mujoco-2026-12-16/cells
exec nice -n 5 .venv/bin/python benchmarks/bench_reward_ceiling.py --env Reacher-v5 --steps 300000 --seeds 0 \
    --reward 'quad10:s8^2=-10,s9^2=-10,a0^2=-1,a1^2=-1' --reward 'quad30:s8^2=-30,s9^2=-30,a0^2=-1,a1^2=-1' \
    --cell $cells/Reacher-v5-proposed-seed0.json --cell $cells/Reacher-v5-proposed-seed1.json \
    --cell $cells/Reacher-v5-proposed-seed2.json > results/reacher-reward-ceiling/bench.txt
