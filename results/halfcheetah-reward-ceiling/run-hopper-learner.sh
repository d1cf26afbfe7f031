#!/bin/bash
# HalfCheetah-v5: the same as run.sh with Hopper-v5's irl learner settings (8 envs x 256 steps, lr 3e-4,
# gae_lambda 0.95): does a learner tuned for locomotion lift the true reward's ceiling? Output: bench-hopper-learner.txt.
cd "$(dirname "$0")/../.." || exit 1
exec nice -n 5 .venv/bin/python benchmarks/bench_reward_ceiling.py --env HalfCheetah-v5 --steps 1000000 --seeds 0 \
    --learner n_envs=8 n_steps=256 gae_lambda=0.95 policy_learning_rate=0.0003 \
    > results/halfcheetah-reward-ceiling/bench-hopper-learner.txt
