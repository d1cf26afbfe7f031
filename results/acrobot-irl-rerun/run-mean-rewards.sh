#!/bin/bash
# After run-epoch-rewards.sh (an earlier epoch's reward swung a fresh learner up on seeds 2, 3 and 4, where the
# returned one did not): the mean of the rewards each IRL run's epochs trained on, for all five seeds, the same
# retrain (B = 1e5, nominal env, 10 held-out test seeds). Chosen before it ran. (2026-12-22, twenty-third session.)
cd "$(dirname "$0")/../.." || exit 1
nice -n 5 .venv/bin/python benchmarks/bench_reward_ceiling.py --env Acrobot-v1 --steps 100000 --skip-true \
    --cell-epoch results/acrobot-irl-rerun/cells/Acrobot-v1-irl-seed0.json:mean \
    --cell-epoch results/acrobot-irl-rerun/cells/Acrobot-v1-irl-seed1.json:mean \
    --cell-epoch results/acrobot-irl-rerun/cells/Acrobot-v1-irl-seed2.json:mean \
    --cell-epoch results/transfer/cells/Acrobot-v1-irl-seed3.json:mean \
    --cell-epoch results/transfer/cells/Acrobot-v1-irl-seed4.json:mean \
    > results/acrobot-irl-rerun/mean_rewards.txt
