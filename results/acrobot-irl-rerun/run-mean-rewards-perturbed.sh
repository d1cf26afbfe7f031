#!/bin/bash
# run-mean-rewards.sh's mean-over-epochs rewards of all five seeds in the study's two changed conditions
# (LINK_MASS_2=2, LINK_LENGTH_1=1.5), the same retrain (a fresh learner, B = 1e5, 10 held-out test seeds).
# Chosen before it ran, after the nominal run. (2026-12-22, twenty-third session.) One process per condition.
cd "$(dirname "$0")/../.." || exit 1
cells=(--cell-epoch results/acrobot-irl-rerun/cells/Acrobot-v1-irl-seed0.json:mean
       --cell-epoch results/acrobot-irl-rerun/cells/Acrobot-v1-irl-seed1.json:mean
       --cell-epoch results/acrobot-irl-rerun/cells/Acrobot-v1-irl-seed2.json:mean
       --cell-epoch results/transfer/cells/Acrobot-v1-irl-seed3.json:mean
       --cell-epoch results/transfer/cells/Acrobot-v1-irl-seed4.json:mean)
for condition in LINK_MASS_2=2 LINK_LENGTH_1=1.5; do
  nice -n 5 .venv/bin/python benchmarks/bench_reward_ceiling.py --env Acrobot-v1 --steps 100000 --skip-true \
      --perturb "$condition" "${cells[@]}" > "results/acrobot-irl-rerun/mean_rewards_$condition.txt" &
done
wait
