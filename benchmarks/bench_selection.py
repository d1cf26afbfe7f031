"""Benchmark of the automated feature selection: time, memory, agreement with the exact KDE.

Demonstrations come from the cached true-reward experts (``core/experts.py``, trained once under
``.cache/experts/``): 200 CartPole-v1 episodes and 100 Acrobot-v1 episodes (reset seeds from
``--rollout-seed``). Acrobot experts finish in ~80 steps, so a second Acrobot case times 100 full
500-step episodes of a uniformly random policy (``acrobot500_*``, 50k states). ``<task>_bag_*``: the
shipped demonstration bags ``bags/<env_id>``; tasks with no rollout case (the MuJoCo robots:
``invertedpendulum_*``, ``reacher_*``, ...) are timed on their shipped bags under their own names.

The exact KDE (every state a reference, every state scored: 1e10 kernel terms for CartPole) takes
minutes on 2 cores; its labels are cached under ``.cache/selection/`` keyed by a hash of the states and
settings (``--cache-dir``). Prints one ``name=value`` line per figure, first the package it imported
(``package``: run with ``PYTHONPATH=<checkout>`` to time another checkout's code with this script).
"""

from __future__ import annotations

import argparse
import hashlib
import resource
import sys
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import spearmanr

from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.core.ranking import f_statistics
from feature4irl_ros.core.selection import SelectionConfig, rank_candidates, select_features
from feature4irl_ros.core.tasks import shipped_tasks
from feature4irl_ros.locate import expert_dir, shipped_bag, work_dir

CACHE = work_dir() / ".cache" / "selection"


def emit(name: str, value: Any) -> None:
    print(f"{name}={value}", flush=True)


def expert(env_id: str) -> Any:
    """The cached expert, else the shipped ``bags/experts/<env>/policy.zip``, else train one (slow)."""
    from feature4irl_ros.core.experts import ExpertPolicy, cached_expert, expert_cache_dir
    from feature4irl_ros.core.tasks import task_settings

    shipped = expert_dir(env_id) / "policy.zip"
    if not (expert_cache_dir() / f"{env_id}-seed0" / "policy.zip").is_file() and shipped.is_file():
        emit(f"{env_id}_expert", shipped)
        return ExpertPolicy.load(shipped, algo=task_settings(env_id)["expert"]["algo"])
    return cached_expert(env_id, seed=0)


def cartpole(seed: int) -> Demonstrations:
    from feature4irl_ros.core.experts import rollout_demonstrations

    return rollout_demonstrations(expert("CartPole-v1"), "CartPole-v1", n_episodes=200, seed=seed)


def acrobot(seed: int) -> Demonstrations:
    from feature4irl_ros.core.experts import rollout_demonstrations

    return rollout_demonstrations(expert("Acrobot-v1"), "Acrobot-v1", n_episodes=100, seed=seed)


def acrobot_random(seed: int) -> Demonstrations:
    from feature4irl_ros.core.experts import rollout_demonstrations

    rng = np.random.default_rng(seed)

    def policy(obs: np.ndarray) -> np.ndarray:
        return np.asarray(rng.integers(0, 3, size=obs.shape[0]))

    return rollout_demonstrations(policy, "Acrobot-v1", n_episodes=100, seed=seed)


def shipped(env_id: str, root: Path | None = None) -> Callable[[int], Demonstrations]:
    """The shipped demonstration bag ``<root>/<env_id>`` (default root: the installation's ``bags/``; the
    rollout seed does not apply)."""
    from feature4irl_ros.bags.reader import read_demonstrations

    return lambda _seed: read_demonstrations(shipped_bag(env_id, root))


def exact_labels(demos: Demonstrations, settings: dict[str, Any], cache: Path = CACHE) -> np.ndarray:
    """H from the exact KDE (cached on disk under ``cache``)."""
    digest = hashlib.sha256(demos.states.tobytes() + demos.lengths.tobytes() + repr(sorted(settings.items()))
                            .encode()).hexdigest()[:20]
    path = cache / f"exact-{digest}.npy"
    if path.is_file():
        return np.load(path)
    start = time.perf_counter()
    result = rank_candidates(demos, SelectionConfig(n_reference=None, max_scored_states=None, **settings))
    emit("exact_kde_s", round(time.perf_counter() - start, 1))
    cache.mkdir(parents=True, exist_ok=True)
    np.save(path, result.labels.labels)
    return result.labels.labels


def bench(tag: str, demos: Demonstrations, *, exact: bool, repeats: int, cache: Path = CACHE) -> None:
    emit(f"{tag}_trajectories", len(demos))
    emit(f"{tag}_states", demos.total_states)
    config = SelectionConfig.for_task(demos.env_id)  # the settings the grid and the selector node use
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fs = select_features(demos, config)
        times.append(time.perf_counter() - start)
    emit(f"{tag}_selection_s", round(min(times), 3))
    emit(f"{tag}_selection_median_s", round(float(np.median(times)), 3))
    emit(f"{tag}_candidates", len(fs.candidate_names))
    emit(f"{tag}_selected", ",".join(fs.names))
    emit(f"{tag}_k", fs.k)
    order = np.argsort(-np.nan_to_num(np.array(fs.candidate_scores), nan=-np.inf), kind="stable")
    emit(f"{tag}_ranking", ",".join(fs.candidate_names[i] for i in order))
    tracemalloc.start()
    select_features(demos, config)
    emit(f"{tag}_selection_peak_alloc_mb", round(tracemalloc.get_traced_memory()[1] / 2**20, 1))
    tracemalloc.stop()
    if not exact:
        return
    settings = {"bandwidth": fs.metadata["bandwidth"], "density_space": fs.metadata["density_space"],
                "aggregate": fs.metadata["aggregate"]}
    truth = exact_labels(demos, settings, cache)
    approx = rank_candidates(demos, SelectionConfig(seed=0, **settings))
    truth_scores = f_statistics(approx.trajectory_features, truth).scores
    valid = np.isfinite(truth_scores)
    emit(f"{tag}_rank_corr", round(float(spearmanr(approx.ranking.scores[valid], truth_scores[valid])[0]), 4))
    emit(f"{tag}_label_rank_corr", round(float(spearmanr(approx.labels.labels, truth)[0]), 4))
    exact_order = np.argsort(-np.where(valid, truth_scores, -np.inf), kind="stable")
    emit(f"{tag}_exact_ranking", ",".join(fs.candidate_names[i] for i in exact_order))
    for seed in (1, 2):
        other = rank_candidates(demos, SelectionConfig(seed=seed, **settings))
        emit(f"{tag}_rank_corr_seed{seed}",
             round(float(spearmanr(other.ranking.scores[valid], truth_scores[valid])[0]), 4))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rollout-seed", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-exact", action="store_true", help="skip the (slow, cached) exact-KDE comparison")
    parser.add_argument("--cache-dir", type=Path, default=CACHE, help="exact-KDE label cache (default: %(default)s)")
    parser.add_argument("--shipped-dir", type=Path, default=None,
                        help="folder of the shipped bags (default: the installation's bags/)")
    parser.add_argument("--tasks", default="cartpole,acrobot,acrobot500,cartpole_bag,acrobot_bag,pendulum_bag,"
                                           "invertedpendulum,reacher")
    args = parser.parse_args(argv)
    import torch

    import feature4irl_ros

    torch.set_num_threads(1)
    makers = {"cartpole": cartpole, "acrobot": acrobot, "acrobot500": acrobot_random,
              **{f"{env_id.split('-')[0].lower()}_bag": shipped(env_id, args.shipped_dir)
                 for env_id in shipped_tasks()}}
    # a task without a rollout case (the MuJoCo robots) is benchmarked on its shipped bag under its own name
    makers.update({tag: shipped(env_id, args.shipped_dir) for env_id in shipped_tasks()
                   if (tag := env_id.split("-")[0].lower()) not in makers})
    unknown = [tag for tag in args.tasks.split(",") if tag not in makers]
    if unknown:
        parser.error(f"unknown --tasks {','.join(unknown)}: choose from {','.join(makers)}")
    emit("package", Path(feature4irl_ros.__file__).parent)
    emit("rollout_seed", args.rollout_seed)
    for tag in args.tasks.split(","):
        bench(tag, makers[tag](args.rollout_seed), exact=not args.no_exact, repeats=args.repeats,
              cache=args.cache_dir)
    emit("peak_rss_mb", round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
