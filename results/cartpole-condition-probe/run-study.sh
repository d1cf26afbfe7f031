#!/bin/bash
# The study (ours, the ceiling, BC, GAIL; seeds 0-7 like results/transfer's CartPole rows; AIRL seeds 0-2) on the two
# CartPole-v1 conditions that run.sh found: tau=0.08 (the rule's pick) and gravity=50. One folder per condition: the
# peer cells cover every condition of a run, so they cannot share results/transfer's. The irl cells (the rewards) and
# the nominal cells are results/transfer's, copied in; so ours retrains on the same θ as the study's other rows.
cd "$(dirname "$0")/../.." || exit 1
for c in tau=0.08 gravity=50; do
  out=results/transfer-cartpole-${c/=/-}
  mkdir -p "$out/cells"
  cp -n results/transfer/cells/CartPole-v1-irl-seed*.json "$out/cells/"
  cp -n results/transfer/cells/CartPole-v1-{ours,ceiling,random,expert}-nominal-seed*.json "$out/cells/"
  cp -n results/cartpole-condition-probe/${c/=/-}/cells/CartPole-v1-*-"$c"-seed*.json "$out/cells/"
  T="nice -n 5 .venv/bin/feature4irl transfer --env CartPole-v1 --perturb $c --name ${out#results/} --workers 1"
  $T --methods random expert ours ceiling bc gail --seeds 0 1 2 3 4 5 6 7
  $T --methods airl --seeds 0 1 2
done
# Outcome (2026-12-25: started in the twenty-fifth session, cut off by its machine's shutdown during tau=0.08's GAIL
# seed 7; rerun 13:35-14:10 UTC, every finished cell reused, load ~2-3 beside the Acrobot study and a test run).
# Normalised, seeds 0-7 (AIRL 0-2): tau=0.08 ours 1.00, ceiling 1.00, BC 0.02, GAIL 0.08, AIRL -0.00;
# gravity=50 ours 0.98, ceiling 1.00, BC 0.08, GAIL 0.48, AIRL 0.06. Every target met in both.
# Tables and per-seed returns: results/transfer-cartpole-tau-0.08/, results/transfer-cartpole-gravity-50/, docs/transfer.md.
