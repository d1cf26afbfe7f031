#!/bin/bash
# CartPole-v1 seeds 5-7 of the transfer study (2026-12-22, twenty-third session): ours (its irl cells first), the
# ceiling, BC and GAIL, the task table's budgets; seeds 0-4 are reused, and the report covers seeds 0-7.
# Over seeds 0-4 force_mag=1 is the one CartPole condition where ours (0.80) is below GAIL's policy (0.84), a gap
# inside the seeds' spread; three more seeds, chosen before they ran, reported whatever they give. AIRL (9.4
# nominal on seeds 0-2: it never balanced) stays at seeds 0-2.
cd "$(dirname "$0")/../.." || exit 1
nice -n 5 .venv/bin/feature4irl transfer --env CartPole-v1 --methods ours ceiling bc gail --seeds 5 6 7 --workers 2
# then the report of all three tasks again (every cell reused; the line above wrote CartPole's alone):
nice -n 5 .venv/bin/feature4irl transfer --env CartPole-v1 Acrobot-v1 Pendulum-v1 --methods random expert --seeds 0 --workers 1
