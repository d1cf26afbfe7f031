#!/bin/bash
# Acrobot-v1 seeds 0-2 of the transfer study's irl cells run again (2026-12-22, twenty-third session), with the
# study's settings, into their own folder, for the IRL run folders (git ignores them; those of seeds 0-2 are gone)
# that `benchmarks/reward_probe.py --epochs` reads, and ours retrained on the new rewards at the study's B = 1e5.
# The committed cells of seeds 0-2 were computed on another VM (2026-12-16/17); θ is reproducible on one CPU only
# (docs/transfer.md), so these are a replicate, reported beside them.
cd "$(dirname "$0")/../.." || exit 1
out=results/acrobot-irl-rerun
mkdir -p "$out/cells"
for f in results/transfer/cells/Acrobot-v1-{random,expert}-*.json; do cp -n "$f" "$out/cells/"; done
nice -n 5 .venv/bin/feature4irl transfer --env Acrobot-v1 --methods ours --seeds 0 1 2 --workers 2 --name acrobot-irl-rerun
nice -n 5 .venv/bin/python benchmarks/reward_probe.py --env Acrobot-v1 --seeds 0 1 2 --epochs --cells "$out/cells" \
    > "$out/reward_probe_acrobot.txt"
