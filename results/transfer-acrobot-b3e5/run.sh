#!/bin/bash
# Acrobot-v1, a longer retrain (B = 3e5, three times the task table's 1e5) on the rewards the transfer study
# learned (its irl cells, copied in, so the same θ), 2026-12-22 (twenty-third session). The question: do the
# rewards of seeds 2-4, which left a fresh learner hanging at -500 in 7 of 9 cells at B = 1e5, swing one up
# when it has more steps, or is hanging where that learner settles on them? A diagnostic, chosen before it ran;
# the study's B stays the task table's.
cd "$(dirname "$0")/../.." || exit 1
out=results/transfer-acrobot-b3e5
mkdir -p "$out/cells"
for f in results/transfer/cells/Acrobot-v1-{irl,random,expert}-*.json; do cp -n "$f" "$out/cells/"; done
nice -n 5 .venv/bin/feature4irl transfer --env Acrobot-v1 --methods ours --seeds 2 3 4 --budget 300000 \
    --workers 2 --name transfer-acrobot-b3e5
