#!/bin/bash
# Reacher-v5, seed 1: the true reward and -w (dx^2 + dy^2) - |a|^2 for w = 3, 10, 100 (as run.sh; output bench-seed1.txt).
cd "$(dirname "$0")/../.." || exit 1
exec nice -n 5 .venv/bin/python benchmarks/bench_reward_ceiling.py --env Reacher-v5 --steps 300000 --seeds 1 \
    --reward 'quad3:s8^2=-3,s9^2=-3,a0^2=-1,a1^2=-1' --reward 'quad10:s8^2=-10,s9^2=-10,a0^2=-1,a1^2=-1' \
    --reward 'quad100:s8^2=-100,s9^2=-100,a0^2=-1,a1^2=-1' > results/reacher-reward-ceiling/bench-seed1.txt
