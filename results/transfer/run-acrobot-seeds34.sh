#!/bin/bash
# Acrobot-v1 seeds 3-4 of the transfer study (2026-12-22, twenty-second session): ours (its irl cells first), the
# ceiling, BC and GAIL, the task table's budgets; seeds 0-2 are reused, and the report covers seeds 0-4.
# Seed 2's learned reward never swung a fresh learner up in two conditions of three, so two more seeds, chosen
# before they ran and reported whatever they give. AIRL stays at seeds 0-2, as on CartPole-v1.
cd "$(dirname "$0")/../.." || exit 1
nice -n 5 .venv/bin/feature4irl transfer --env Acrobot-v1 --methods ours ceiling bc gail --seeds 3 4 --workers 1
# then the report of all three tasks again (every cell reused; the line above wrote Acrobot's alone):
nice -n 5 .venv/bin/feature4irl transfer --env CartPole-v1 Acrobot-v1 Pendulum-v1 --methods random expert --seeds 0 --workers 1
