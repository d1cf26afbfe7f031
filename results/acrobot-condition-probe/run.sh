#!/bin/bash
# Acrobot-v1: conditions where the true-reward ceiling recovers (2026-12-25, twenty-fifth session), by the rule of
# results/cartpole-condition-probe/run.sh, fixed before anything below ran. The study's two Acrobot conditions have
# ceilings of 0.86 (LINK_MASS_2=2) and 0.89 (LINK_LENGTH_1=1.5) over seeds 0-2, both under that rule's 0.9.
#   1. candidates: the conditions of the 2026-12-16 expert sweep (docs/transfer.md, "Default conditions") with an
#      expert drop >= 40 % that the study does not hold: LINK_MASS_2=3, LINK_LENGTH_1=2, LINK_MASS_1=2, LINK_MASS_1=3;
#      the expert and random as-is, measured again here;
#   2. the ceiling (task table learner, B = 1e5, seeds 0-2) on those; a condition qualifies at a mean normalised
#      ceiling >= 0.9;
#   3. every qualifying condition goes through the study (ours, the ceiling, BC, GAIL on seeds 0-4, as the study's
#      Acrobot rows; AIRL seeds 0-2), and all are reported. Ours, BC and GAIL do not run here.
# The nominal ceiling cells of seeds 0-2 are results/transfer's, copied in.
cd "$(dirname "$0")/../.." || exit 1
out=results/acrobot-condition-probe
for c in LINK_MASS_2=3 LINK_LENGTH_1=2 LINK_MASS_1=2 LINK_MASS_1=3; do
  mkdir -p "$out/${c/=/-}/cells"
  cp -n results/transfer/cells/Acrobot-v1-{ceiling,random,expert}-nominal-seed[012].json "$out/${c/=/-}/cells/"
  nice -n 5 .venv/bin/feature4irl transfer --env Acrobot-v1 --methods random expert ceiling --seeds 0 1 2 \
      --perturb "$c" --workers 1 --name acrobot-condition-probe/"${c/=/-}"
done
# Outcome (05:23-05:41 UTC, load ~2 beside the CartPole study): expert drop / mean normalised ceiling, seeds 0-2:
# LINK_MASS_2=3 309 % / 0.42, LINK_LENGTH_1=2 86 % / 0.75, LINK_MASS_1=2 43 % / 0.93, LINK_MASS_1=3 68 % / 0.8985.
# Qualifying: LINK_MASS_1=2 only (LINK_MASS_1=3 misses 0.9 by 0.0015 and is not run on, by the rule).
# Next: bash results/acrobot-condition-probe/run-study.sh
