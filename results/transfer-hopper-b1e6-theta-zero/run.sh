#!/bin/bash
# Hopper-v5 transfer at B = 1e6 with the rewards learned at θ₀ = 0 (results/hopper-theta-zero, seeds 0-2).
# Only the ours cells are new: the ceiling, expert and random cells do not depend on the rewards, so the
# B = 1e6 studies' cells are copied in and the cache reuses them. Friction (and nominal) first, then the torso.
cd "$(dirname "$0")/../.." || exit 1
out=results/transfer-hopper-b1e6-theta-zero
for src in results/transfer-hopper-b1e6 results/transfer-hopper-b1e6-seed2; do
    cp -n "$src"/cells/Hopper-v5-{ceiling,expert,random}-*.json "$out/cells/"
done
T="nice -n 5 .venv/bin/feature4irl transfer --env Hopper-v5 --methods ours ceiling --seeds 0 1 2 --budget 1000000
   --irl theta_init=zero --irl-from results/hopper-theta-zero --workers 2 --name transfer-hopper-b1e6-theta-zero"
$T --perturb 'model.geom_friction[foot_geom][0]=1.6'
$T
