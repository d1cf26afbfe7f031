#!/bin/bash
# Seeds 3 and 4 of the same study (after run.sh): ours on the θ₀ = 0 grid cells of seeds 3-4
# (results/hopper-theta-zero/run-fresh-seeds.sh) and the ceiling, the heavier torso (with nominal) first.
cd "$(dirname "$0")/../.." || exit 1
T="nice -n 5 .venv/bin/feature4irl transfer --env Hopper-v5 --methods ours ceiling --seeds 3 4 --budget 1000000
   --irl theta_init=zero --irl-from results/hopper-theta-zero --workers 2 --name transfer-hopper-b1e6-theta-zero"
$T --perturb 'model.body_mass[torso]=4.9'
$T
