#!/bin/bash
# HalfCheetah-v5: a fresh learner (the task table's irl PPO, 4 envs, batch 64, [64, 64], no VecNormalize) on the
# true reward for 1e6 env steps, the grid's whole IRL budget (20 epochs x 5e4), seed 0. Output: bench.txt beside this file.
cd "$(dirname "$0")/../.." || exit 1
exec nice -n 5 .venv/bin/python benchmarks/bench_reward_ceiling.py --env HalfCheetah-v5 --steps 1000000 --seeds 0 \
    > results/halfcheetah-reward-ceiling/bench.txt
