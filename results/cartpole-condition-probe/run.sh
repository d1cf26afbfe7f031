#!/bin/bash
# CartPole-v1: a second changed condition where the true-reward ceiling recovers (2026-12-25, twenty-fifth session).
# Issue 14 asks for at least two perturbations per task "chosen where the ceiling recovers". Of the study's
# CartPole conditions only length=0.75 meets that (ceiling 1.00); force_mag=1's ceiling is 0.70 at B = 5e4 (0.79 at
# 1e5) and reset_noise=4 does not hurt the expert. The rule, fixed before anything below ran:
#   1. expert as-is (the shipped expert, 10 test seeds) on each candidate; keep those with a drop >= 20 %;
#   2. the ceiling (task table learner, B = 5e4, seeds 0-2) on those; a condition qualifies when the ceiling's
#      mean normalised score is >= 0.9;
#   3. the qualifying condition with the largest expert drop whose key is not `length` (length=0.75 is the study's
#      already); if none, the qualifying `length` one with the largest drop. Only then do ours and the peers run on it
#      (planned as results/transfer-cartpole-second-condition/run.sh; written as run-study.sh beside this script,
#      which runs both qualifying conditions: see the outcome at the end).
# Ours, BC and GAIL did not run on any candidate here.
cd "$(dirname "$0")/../.." || exit 1
out=results/cartpole-condition-probe
T="nice -n 5 .venv/bin/feature4irl transfer --env CartPole-v1 --seeds 0 --workers 1"
for c in length=1.5 gravity=20 gravity=4.9 tau=0.04 masscart=0.2 force_mag=30 masspole=0.02; do
  $T --methods random expert --perturb "$c" --name cartpole-condition-probe/"${c/=/-}"
done
# Only length=1.5 dropped (97 %); every other candidate above kept 500. Stronger values of the other keys, the same step 1:
for c in gravity=50 tau=0.08 masscart=15 masspole=4; do
  $T --methods random expert --perturb "$c" --name cartpole-condition-probe/"${c/=/-}"
done
# Step 2 (the nominal ceiling cells of seeds 0-2 copied in from results/transfer/cells, except for length-1.5):
# the ceiling on the four with a drop >= 20 % (length=1.5 97 %, tau=0.08 97 %, gravity=50 89 %, masscart=15 62 %).
for c in tau-0.08 gravity-50 masscart-15; do mkdir -p $out/$c/cells; cp -n results/transfer/cells/CartPole-v1-ceiling-nominal-seed[012].json $out/$c/cells/; done
for c in length=1.5 tau=0.08 gravity=50 masscart=15; do
  $T --methods random expert ceiling --seeds 0 1 2 --perturb "$c" --name cartpole-condition-probe/"${c/=/-}"
done
# Outcome (04:10-04:19 UTC, load ~2 beside one Hopper AIRL cell): ceiling seeds 0-2 normalised length=1.5 0.85,
# tau=0.08 1.00, gravity=50 1.00, masscart=15 0.81. Qualifying: tau=0.08 (drop 97 %) and gravity=50 (89 %); the rule
# picks tau=0.08. Decided before either ran: both qualifying conditions go through the study, both are reported.
# Next: bash results/cartpole-condition-probe/run-study.sh
