#!/bin/bash
# Hopper-v5 proposed cells, seeds 0-2, on a 52-episode bag (28 episodes of 1,000 steps, issue 13's
# 25 × 1,000) at the task table's θ₀ = 0; the shipped bag then had 25 episodes, 14 of 1,000 steps.
# Since 2026-12-21 this recording is the shipped bag (bags/Hopper-v5, the same checksums).
# The bag: the shipped record command and seed with --episodes 52 (on the machine that recorded the
# 25-episode bag it extended that bag episode for episode; on this one its first 25 episodes differ in
# floats, docs/experiments.md); $FEATURE4IRL_SHIPPED_DIR points the grid at it, with the shipped expert
# beside it for the references. Each cell stores the bag's checksums.
set -euo pipefail
cd "$(dirname "$0")/../.."
bags=${BAGS52:-/tmp/bags52}
if [[ ! -f "$bags/Hopper-v5/metadata.yaml" ]]; then
  .venv/bin/feature4irl record --env Hopper-v5 --episodes 52 --seed 0 --out "$bags/Hopper-v5"
fi
cp bags/manifest.json "$bags/manifest.json"
mkdir -p "$bags/experts" && ln -sfn "$PWD/bags/experts/Hopper-v5" "$bags/experts/Hopper-v5"
FEATURE4IRL_SHIPPED_DIR="$bags" exec nice -n 5 .venv/bin/feature4irl experiments \
    --name hopper-52-episode-theta-zero --tasks Hopper-v5 --methods proposed --seeds 0 1 2 --workers 2
