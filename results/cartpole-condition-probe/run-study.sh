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
