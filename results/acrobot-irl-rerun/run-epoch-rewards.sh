#!/bin/bash
# Does an earlier epoch's reward swing a fresh learner up where the returned one does not? (2026-12-22, twenty-third
# session.) For Acrobot-v1 seeds 2, 3 and 4, the epoch (2-10) whose reward gave the largest mixed0.75 margin in
# `reward_probe.py --epochs` (seed 2: epoch 2, 15.8; seed 3: epoch 6, -2.6, still below zero; seed 4: epoch 4, 9.8),
# chosen before this ran, plus seed 2's returned reward as a check against the study's ours cell (-500.0 nominal).
# A fresh learner, the study's B = 1e5 env steps, nominal env, the 10 held-out test seeds.
cd "$(dirname "$0")/../.." || exit 1
nice -n 5 .venv/bin/python benchmarks/bench_reward_ceiling.py --env Acrobot-v1 --steps 100000 --skip-true \
    --cell results/acrobot-irl-rerun/cells/Acrobot-v1-irl-seed2.json \
    --cell-epoch results/acrobot-irl-rerun/cells/Acrobot-v1-irl-seed2.json:2 \
    --cell-epoch results/transfer/cells/Acrobot-v1-irl-seed3.json:6 \
    --cell-epoch results/transfer/cells/Acrobot-v1-irl-seed4.json:4 \
    > results/acrobot-irl-rerun/epoch_rewards.txt
