"""Re-evaluates the shipped experts on their held-out seeds and compares with their stats.json.

For each task: verifies the policy's SHA-256 from ``bags/experts/<task>/stats.json``, loads it (with its
``obs_rms.json``), runs the evaluation episodes (reset seeds 1,000,000 + i, deterministic actions, true
reward) and prints ``name=value`` lines: the mean/std return, the benchmark threshold, whether it is met
and whether the numbers equal the stored ones. Exit 1 if a benchmark is missed or a number differs.

    .venv/bin/python benchmarks/eval_experts.py [--tasks CartPole-v1 ...] [--episodes 100]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from feature4irl_ros.core.evaluation import EVAL_SEED_BASE
from feature4irl_ros.core.experts import ExpertPolicy, evaluate_expert
from feature4irl_ros.core.tasks import shipped_tasks, task_settings
from feature4irl_ros.locate import shipped_dir

BAGS, SHIPPED = shipped_dir(), shipped_tasks()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tasks", nargs="*", default=list(SHIPPED), choices=list(SHIPPED))
    parser.add_argument("--episodes", type=int, default=None, help="default: the number stats.json was made with")
    args = parser.parse_args()
    torch.set_num_threads(1)
    ok = True
    for env_id in args.tasks:
        folder = BAGS / "experts" / env_id
        stats = json.loads((folder / "stats.json").read_text())
        episodes = args.episodes or int(stats["eval_episodes"])
        policy = ExpertPolicy.load(Path(folder / "policy.zip"), algo=stats["algo"],
                                   expected_sha256=stats["sha256"]["policy.zip"])
        start = time.perf_counter()
        returns = evaluate_expert(policy, env_id, n_episodes=episodes)
        threshold = float(task_settings(env_id)["expert"]["benchmark_min_mean"])
        mean, std = float(np.mean(returns)), float(np.std(returns))
        meets = mean >= threshold
        same = episodes == int(stats["eval_episodes"]) and np.isclose(mean, stats["mean_return"]) \
            and np.isclose(std, stats["std_return"])
        ok &= meets and (same or episodes != int(stats["eval_episodes"]))
        print(f"{env_id}_eval_seeds={EVAL_SEED_BASE}..{EVAL_SEED_BASE + episodes - 1}")
        print(f"{env_id}_mean_return={mean:.2f}")
        print(f"{env_id}_std_return={std:.2f}")
        print(f"{env_id}_benchmark_min_mean={threshold}")
        print(f"{env_id}_meets_benchmark={meets}")
        print(f"{env_id}_matches_stats_json={same}")
        print(f"{env_id}_eval_wall_s={time.perf_counter() - start:.1f}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
