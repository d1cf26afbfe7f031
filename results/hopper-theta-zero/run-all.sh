#!/bin/bash
# The `all` baseline (77 candidates) of Hopper-v5 at θ₀ = 0, seeds 0-2: seeds 0 and 2 in one job, seed 1 in the other.
cd "$(dirname "$0")/../.." || exit 1
F="nice -n 5 .venv/bin/feature4irl experiments --name hopper-theta-zero --tasks Hopper-v5 --methods all --workers 1 --irl theta_init=zero"
{ $F --seeds 0 && $F --seeds 2; } &
$F --seeds 1 &
wait
