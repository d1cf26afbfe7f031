#!/bin/bash
# CartPole-v1 transfer with θ₀ = 0 for the IRL cells (2026-12-22, twentieth session): the setting the
# sample-efficiency study already uses for ours (chosen there on seeds 0-2 and checked on fresh seeds 3-5,
# docs/peers.md), here on every seed of the main study (0-4), all reported. The task table keeps θ₀ ~ U[-1, 1].
# The ceiling, expert and random cells do not depend on θ₀: the main study's are copied in and reused; BC and
# GAIL (the same cells, results/transfer/table.md) are compared in docs/transfer.md.
cd "$(dirname "$0")/../.." || exit 1
out=results/transfer-cartpole-theta-zero
mkdir -p "$out/cells"
cp -n results/transfer/cells/CartPole-v1-{ceiling,expert,random}-*.json "$out/cells/"
nice -n 5 .venv/bin/feature4irl transfer --env CartPole-v1 --methods random expert ours ceiling --seeds 0 1 2 3 4 \
    --irl theta_init=zero --workers 1 --name transfer-cartpole-theta-zero
