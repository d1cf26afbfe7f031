"""``feature4irl train-expert``: train a true-reward expert, evaluate it on held-out seeds, save it.

Output folder (default ``bags/experts/<env_id>/``): ``policy.zip`` (+ ``obs_rms.json`` when the task
normalises observations) and ``stats.json`` with the evaluation, the hyperparameters, the seed and
the SHA-256 of every file, verified by the expert node before it unpickles the policy.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from feature4irl_ros import __version__
from feature4irl_ros.core.evaluation import EVAL_SEED_BASE
from feature4irl_ros.core.experts import OBS_STATS_FILE, ExpertPolicy, evaluate_expert, sha256_of, train_expert
from feature4irl_ros.core.tasks import task_settings
from feature4irl_ros.errors import InputError
from feature4irl_ros.locate import expert_dir, work_dir


def train_and_save(env_id: str, *, seed: int, out_dir: Path, total_timesteps: int | None = None,
                   eval_episodes: int = 100, progress: bool = True, checkpoint_dir: Path | None = None,
                   checkpoint_every: int = 0) -> dict[str, Any]:
    """Trains, evaluates on ``eval_episodes`` held-out seeds, writes the folder; returns the stats.

    ``checkpoint_dir``/``checkpoint_every``: as :func:`~feature4irl_ros.core.experts.train_expert`.
    """
    start = time.perf_counter()
    policy = train_expert(env_id, seed=seed, total_timesteps=total_timesteps, progress=progress,
                          checkpoint_dir=checkpoint_dir, checkpoint_every=checkpoint_every)
    return save_expert(policy, env_id, seed=seed, out_dir=out_dir, total_timesteps=total_timesteps,
                       train_s=time.perf_counter() - start, eval_episodes=eval_episodes)


def save_expert(policy: ExpertPolicy, env_id: str, *, seed: int, out_dir: Path, total_timesteps: int | None,
                train_s: float, eval_episodes: int = 100) -> dict[str, Any]:
    """Writes a trained expert's folder (policy, statistics, ``stats.json`` after evaluating it on
    ``eval_episodes`` held-out seeds) and returns the stats; ``train_s``: its training wall time (s)."""
    settings = task_settings(env_id)["expert"]
    out_dir.mkdir(parents=True, exist_ok=True)
    policy.save(out_dir)
    returns = evaluate_expert(policy, env_id, n_episodes=eval_episodes)
    files = sorted(p for p in out_dir.iterdir() if p.name in ("policy.zip", OBS_STATS_FILE))
    stats = {
        "env_id": env_id,
        "algo": settings["algo"],
        "seed": seed,
        "total_timesteps": int(total_timesteps or settings["total_timesteps"]),
        "hyperparams": settings.get("hyperparams", {}),
        "normalize": bool(settings.get("normalize")),
        "train_wall_s": round(train_s, 1),
        "eval_episodes": eval_episodes,
        "eval_seeds": f"{EVAL_SEED_BASE}..{EVAL_SEED_BASE + eval_episodes - 1}",
        "eval_deterministic": True,
        "mean_return": float(np.mean(returns)),
        "std_return": float(np.std(returns)),
        "min_return": float(np.min(returns)),
        "max_return": float(np.max(returns)),
        "benchmark_min_mean": settings.get("benchmark_min_mean"),
        "meets_benchmark": settings.get("benchmark_min_mean") is None
        or float(np.mean(returns)) >= float(settings["benchmark_min_mean"]),
        "sha256": {p.name: sha256_of(p) for p in files},
        "package_version": __version__,
        "python": platform.python_version(),
        "versions": {name: metadata.version(name) for name in ("stable_baselines3", "torch", "gymnasium", "numpy")},
    }
    (out_dir / "stats.json").write_text(json.dumps(stats, indent=2) + "\n")
    return stats


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("train-expert", help="train a true-reward expert policy and evaluate it")
    parser.add_argument("--env", required=True, help="gymnasium id, e.g. CartPole-v1")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timesteps", type=int, default=None, help="override the task table's budget")
    parser.add_argument("--eval-episodes", type=int, default=100)
    parser.add_argument("--out", type=Path, default=None, help="output folder (default bags/experts/<env>)")
    parser.add_argument("--checkpoint-dir", type=Path, default=None,
                        help="where the policy so far is saved every --checkpoint-every steps and on Ctrl-C "
                             "(default .cache/train-expert/<env>-seed<seed>/ in the working folder)")
    parser.add_argument("--checkpoint-every", type=int, default=100_000,
                        help="env steps between checkpoints (default 100000; 0 = only on Ctrl-C)")
    parser.add_argument("--no-progress", action="store_true")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    out = args.out or expert_dir(args.env)
    if args.checkpoint_every < 0:
        raise InputError(f"--checkpoint-every must be >= 0 env steps, got {args.checkpoint_every}")
    checkpoints = args.checkpoint_dir or work_dir() / ".cache" / "train-expert" / f"{args.env}-seed{args.seed}"
    stats = train_and_save(args.env, seed=args.seed, out_dir=out, total_timesteps=args.timesteps,
                           eval_episodes=args.eval_episodes, progress=not args.no_progress,
                           checkpoint_dir=checkpoints, checkpoint_every=args.checkpoint_every)
    for key in ("env_id", "seed", "total_timesteps", "train_wall_s", "eval_episodes", "mean_return", "std_return",
                "min_return", "max_return", "meets_benchmark"):
        print(f"{key}={stats[key]}")
    print(f"policy={out / 'policy.zip'}")
    return 0 if stats["meets_benchmark"] else 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="feature4irl-train-expert")
    sub = parser.add_subparsers(required=True)
    register(sub)
    args = parser.parse_args(["train-expert", *(argv or [])] if argv is not None else None)
    return int(args.func(args))
