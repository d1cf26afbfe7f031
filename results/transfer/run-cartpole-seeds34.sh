#!/bin/bash
# CartPole-v1 seeds 3-4 of the transfer study (2026-12-22, eighteenth session): ours (its irl cells first), the
# ceiling, BC and GAIL, the task table's budgets; seeds 0-2 are reused, and the report covers seeds 0-4.
# AIRL (9.4 nominal on seeds 0-2: it never balanced) is left at seeds 0-2.
cd "$(dirname "$0")/../.." || exit 1
nice -n 5 .venv/bin/feature4irl transfer --env CartPole-v1 --methods ours ceiling bc gail --seeds 3 4 --workers 2
# then the report of all three tasks again (every cell reused; the line above wrote CartPole's alone):
nice -n 5 .venv/bin/feature4irl transfer --env CartPole-v1 Acrobot-v1 Pendulum-v1 --methods random expert --seeds 0 --workers 1
