#!/bin/bash
# Acrobot-v1 with the task table's irl.returned_reward = "epoch_mean" (2026-12-25, twenty-fourth session): the
# reward handed to the retrained learner is the mean of the rewards the IRL epochs trained on. Its irl cells and
# ours cells are stale under the new setting and run again, seeds 0-4; the ceiling, BC, GAIL, random and expert
# cells do not depend on it and are reused. The best-gap cells they replace: results/transfer-acrobot-best-gap/.
cd "$(dirname "$0")/../.." || exit 1
nice -n 5 .venv/bin/feature4irl transfer --env Acrobot-v1 --methods ours --seeds 0 1 2 3 4 --workers 2
# then the report of all three tasks again (every cell reused; the line above wrote Acrobot's alone):
nice -n 5 .venv/bin/feature4irl transfer --env CartPole-v1 Acrobot-v1 Pendulum-v1 --methods random expert --seeds 0 --workers 1
