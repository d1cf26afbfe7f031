"""The IRL learner's settings on the true reward: env steps vs held-out return, two settings side by side.

A fresh learner (``core.transfer.retrain``, the ceiling of ``feature4irl transfer``) is trained on the
true reward with the task table's ``irl`` learner, and again with each ``--variant`` (JSON of
``LearnerConfig`` overrides), on the same seeds and budget in one run, and evaluated deterministically
on the 10 held-out test seeds. Prints ``<tag>_<variant>_return_mean`` / ``_train_s`` and the ratio of
each variant's mean return to the task table's.

    python benchmarks/bench_learner_settings.py --env Hopper-v5 --steps 200000 \
        --variant '{"n_envs": 8, "policy_learning_rate": 3e-4, "algo_kwargs": {"n_steps": 256, "gae_lambda": 0.95}}'
"""

from __future__ import annotations

import argparse
import json
import os
import platform

from bench_selection import emit  # the benchmarks' name=value printer (same folder)

from feature4irl_ros.core.learners import LearnerConfig
from feature4irl_ros.core.perturbation import Condition
from feature4irl_ros.core.transfer import retrain


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True)
    parser.add_argument("--steps", type=int, default=200_000, help="env steps per learner")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--variant", action="append", default=[], help="JSON LearnerConfig overrides")
    args = parser.parse_args()
    tag = args.env.split("-")[0].lower()
    emit("machine", f"{platform.node()} {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f} at start")
    emit("budget", f"{args.steps} env steps, seeds {args.seeds}")
    settings = {"table": {}, **{f"v{i}": json.loads(text) for i, text in enumerate(args.variant, 1)}}
    means: dict[str, float] = {}
    for label, overrides in settings.items():
        config = LearnerConfig.from_task(args.env, timesteps_per_epoch=args.steps, **overrides)
        emit(f"{tag}_{label}_config", json.dumps(config.to_dict(), sort_keys=True))
        returns, wall = [], 0.0
        for seed in args.seeds:
            record = retrain(args.env, config, steps=args.steps, seed=seed, condition=Condition(), reward=None)
            emit(f"{tag}_{label}_seed{seed}_return", round(record["return_mean"], 1))
            returns.append(record["return_mean"])
            wall += record["train_s"]
        means[label] = sum(returns) / len(returns)
        emit(f"{tag}_{label}_return_mean", round(means[label], 1))
        emit(f"{tag}_{label}_train_s", round(wall, 1))
    for label in settings:
        if label != "table" and means["table"] != 0:
            emit(f"{tag}_{label}_over_table", round(means[label] / means["table"], 3))
    emit("load_at_end", f"{os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
