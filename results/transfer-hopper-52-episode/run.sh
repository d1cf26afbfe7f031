#!/bin/bash
# Hopper-v5 transfer at B = 1e6 on the shipped 52-episode bag (since 2026-12-21): the rewards are the
# grid's θ₀ = 0 proposed cells on that bag (results/mujoco-2026-12-16, seeds 0-2), the peers train on it.
# The ceiling, expert and random cells read no bag, so the B = 1e6 study's cells are copied in and reused.
cd "$(dirname "$0")/../.." || exit 1
out=results/transfer-hopper-52-episode
cp -n results/transfer-hopper-b1e6-theta-zero/cells/Hopper-v5-ceiling-*-seed[012].json "$out/cells/"
cp -n results/transfer-hopper-b1e6-theta-zero/cells/Hopper-v5-{expert,random}-*.json "$out/cells/"
T="nice -n 5 .venv/bin/feature4irl transfer --env Hopper-v5 --seeds 0 1 2 --budget 1000000 --name transfer-hopper-52-episode"
$T --methods ours ceiling --irl-from results/mujoco-2026-12-16 --workers 2
$T --methods bc gail --workers 2
# 2026-12-21 (sixteenth session): the ours cells of seeds 0-1 and BC ran; the run was stopped before seed 2 and GAIL
# for lack of time (this VM ran Hopper PPO at 300-650 env steps/s a process). BC alone:
#   nice -n 5 .venv/bin/feature4irl transfer --env Hopper-v5 --seeds 0 1 2 --budget 1000000 --name transfer-hopper-52-episode --methods bc --workers 1
# 2026-12-21 (seventeenth session): resumed 21:08 UTC; ours seed 2 ran (three cells, 2,396-3,645 s each). GAIL started
# 22:47 and was stopped (Ctrl-C) at 49,152 of 1e6 generator steps: about 130 env steps/s a process on this VM.
# 2026-12-22 (nineteenth session): GAIL ran, seeds 0-2 one at a time (03:24-04:11 UTC, 686-1,035 s a seed):
#   nice -n 5 .venv/bin/feature4irl transfer --env Hopper-v5 --seeds 0 1 2 --budget 1000000 --name transfer-hopper-52-episode --methods gail --workers 1
# 2026-12-22 (twentieth session): AIRL, seed 0 only (its generator and three 1e6-step retrains, about an hour here):
#   nice -n 5 .venv/bin/feature4irl transfer --env Hopper-v5 --seeds 0 --budget 1000000 --name transfer-hopper-52-episode --methods airl --workers 1
# 2026-12-25 (twenty-sixth session): AIRL seeds 1-2 side by side (14:10-14:48 UTC, 2,227 and 2,296 s a cell, the machine
# otherwise idle); over seeds 0-2 AIRL scores 0.15 / 0.04 / 0.31 (nominal / torso / friction):
#   nice -n 5 .venv/bin/feature4irl transfer --env Hopper-v5 --seeds 1 2 --budget 1000000 --name transfer-hopper-52-episode --methods airl --workers 2
