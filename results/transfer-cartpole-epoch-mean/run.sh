#!/bin/bash
# CartPole-v1 transfer with the mean-over-epochs reward handed on (--irl returned_reward=epoch_mean; 2026-12-25,
# twenty-fourth session): does the setting Acrobot-v1 now uses also help CartPole-v1, where ours misses GAIL at
# force_mag=1? Every seed of the main study (0-7), all reported; the task table keeps best_gap for CartPole-v1.
# The ceiling, expert and random cells do not depend on it: the main study's are copied in and reused; BC and
# GAIL (the same cells, results/transfer/table.md) are compared in docs/transfer.md.
cd "$(dirname "$0")/../.." || exit 1
out=results/transfer-cartpole-epoch-mean
mkdir -p "$out/cells"
cp -n results/transfer/cells/CartPole-v1-{ceiling,expert,random}-*.json "$out/cells/"
nice -n 5 .venv/bin/feature4irl transfer --env CartPole-v1 --methods random expert ours ceiling --seeds 0 1 2 3 4 5 6 7 \
    --irl returned_reward=epoch_mean --workers 2 --name transfer-cartpole-epoch-mean
