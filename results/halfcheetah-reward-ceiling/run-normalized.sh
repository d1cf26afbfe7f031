#!/bin/bash
# HalfCheetah-v5: the task table's irl learner on the true reward for 1e6 env steps, seed 0, with and without
# normalize_observations (SB3 VecNormalize on observations only), side by side in one run on one machine.
# Output: bench-normalized.txt and bench-unnormalized-same-run.txt beside this file; progress lines on stderr.
cd "$(dirname "$0")/../.." || exit 1
out=results/halfcheetah-reward-ceiling
B="nice -n 5 .venv/bin/python benchmarks/bench_reward_ceiling.py --env HalfCheetah-v5 --steps 1000000 --seeds 0"
$B --learner normalize_observations=true > $out/bench-normalized.txt &
$B > $out/bench-unnormalized-same-run.txt &
wait
