#!/bin/bash
# AIRL on Hopper-v5 for seeds 1 and 2 beside seed 0 of results/transfer-hopper/ (B = 5e5, the task table's),
# in a folder of its own: AIRL's cells do not depend on the IRL settings, but that folder's ours cells
# (learned at the uniform θ₀ of before 2026-12-21) no longer match the task table, so a call into it would
# drop them from its table. Seed 0's cell and the random/expert cells are copied in and reused.
cd "$(dirname "$0")/../.." || exit 1
src=results/transfer-hopper out=results/transfer-hopper-airl
cp -n "$src"/cells/Hopper-v5-{airl,random,expert}-*.json "$out/cells/"
cp -rn "$src"/peers/Hopper-v5-airl-seed0 "$out/peers/"
exec nice -n 5 .venv/bin/feature4irl transfer --env Hopper-v5 --methods random expert airl --seeds 0 1 2 \
    --workers 2 --name transfer-hopper-airl
