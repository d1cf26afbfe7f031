#!/bin/bash
# The Hopper-v5 bag re-recorded with 45 and 52 episodes (same command and seed as the shipped 25-episode one,
# which they extend episode for episode), and the task table's selection on each, seeds 0-2.
cd "$(dirname "$0")/../.."
.venv/bin/feature4irl record --env Hopper-v5 --episodes 45 --seed 0 --out /tmp/hopper45
.venv/bin/feature4irl record --env Hopper-v5 --episodes 52 --seed 0 --out /tmp/bags52/Hopper-v5
.venv/bin/python - <<'PY'
import time
from feature4irl_ros.bags.reader import read_demonstrations
from feature4irl_ros.core.selection import SelectionConfig, select_features
for bag in ("bags/Hopper-v5", "/tmp/hopper45", "/tmp/bags52/Hopper-v5"):
    d = read_demonstrations(bag)
    print(bag, len(d), "episodes,", sum(len(e.states) >= 1000 for e in d.episodes), "of 1,000 steps,", d.total_states, "states")
    for s in (0, 1, 2):
        t = time.perf_counter()
        fs = select_features(d, SelectionConfig.for_task("Hopper-v5", seed=s), env_id="Hopper-v5")
        print(" seed", s, fs.names, fs.readable_names, f"{time.perf_counter() - t:.2f} s")
PY
du -sh /tmp/hopper45 /tmp/bags52/Hopper-v5
