"""The per-task settings table (``data/tasks.json``), keyed by gymnasium id.

Tasks not in the table still work: :func:`task_settings` returns generic defaults derived from the
environment's spaces, so nothing here is required to run on a new gymnasium id.
"""

from __future__ import annotations

import copy
import functools
import json
from collections.abc import Mapping
from importlib import resources
from typing import TYPE_CHECKING, Any

import gymnasium as gym

from feature4irl_ros.errors import InputError

if TYPE_CHECKING:
    from feature4irl_ros.core.perturbation import Condition


@functools.cache
def _table() -> dict[str, Any]:
    text = resources.files("feature4irl_ros").joinpath("data/tasks.json").read_text()
    table: dict[str, Any] = json.loads(text)
    table.pop("_comment", None)
    return table


def known_tasks() -> list[str]:
    """Gymnasium ids that have an entry in the table."""
    return sorted(_table())


def tasks_with(section: str) -> list[str]:
    """Gymnasium ids whose entry has ``section`` (e.g. ``"experiments"``, ``"shipped"``), in table order."""
    return [env_id for env_id, entry in _table().items() if section in entry]


def shipped_tasks() -> dict[str, int]:
    """Tasks with a shipped expert and bag: gymnasium id -> episodes in the shipped bag."""
    return {env_id: int(_table()[env_id]["shipped"]["episodes"]) for env_id in tasks_with("shipped")}


def selection_settings(env_id: str | None) -> dict[str, Any]:
    """The task table's ``selection`` overrides of :class:`~feature4irl_ros.core.selection.SelectionConfig`
    for ``env_id`` (keys starting with ``_`` are notes); empty for ids without one or not in the table."""
    entry = _table().get(env_id or "", {}).get("selection", {})
    return {key: value for key, value in entry.items() if not key.startswith("_")}


def is_discrete(env_id: str) -> bool:
    """True when the env's action space is ``Discrete`` (PPO learner), False for ``Box`` (SAC)."""
    env = make_env(env_id)
    try:
        return isinstance(env.action_space, gym.spaces.Discrete)
    finally:
        env.close()


def make_env(env_id: str, **kwargs: Any) -> gym.Env:
    """``gym.make`` with an error that says how to list valid ids."""
    try:
        return gym.make(env_id, **kwargs)
    except gym.error.Error as error:
        raise InputError(
            f"unknown or unusable gymnasium id '{env_id}': {error}. "
            f"Tasks with tuned settings: {', '.join(known_tasks())}"
        ) from error


def make_perturbed_env(env_id: str, settings: Mapping[str, float], reset_noise: float = 1.0) -> gym.Env:
    """:func:`make_env` with ``KEY=VALUE`` dynamics changes applied and the reset distribution widened
    ``reset_noise``-fold (:mod:`feature4irl_ros.core.perturbation`)."""
    from feature4irl_ros.core.perturbation import apply_perturbations, reset_noise_kwargs, scale_reset

    table = task_settings(env_id).get("perturbation", {})
    kwargs = reset_noise_kwargs(env_id, reset_noise)
    env = scale_reset(make_env(env_id, **kwargs), reset_noise, table.get("reset_options"), made_with=kwargs)
    if settings:
        apply_perturbations(env, settings, derived=table.get("derived"))
    return env


def make_condition_env(env_id: str, condition: Condition | None = None) -> gym.Env:
    """:func:`make_env` for ``condition`` None (the nominal env, untouched), else
    :func:`make_perturbed_env` with the condition's settings and reset-noise factor."""
    if condition is None:
        return make_env(env_id)
    return make_perturbed_env(env_id, condition.settings, condition.reset_noise)


def task_settings(env_id: str) -> dict[str, Any]:
    """A deep copy of the settings for ``env_id`` (generic defaults for ids not in the table)."""
    table = _table()
    if env_id in table:
        return copy.deepcopy(table[env_id])
    discrete = is_discrete(env_id)
    algo = "ppo" if discrete else "sac"
    return {
        "state_names": [],
        "threshold": None,
        "expert": {"algo": algo, "total_timesteps": 100000, "normalize": False, "hyperparams": {},
                   "benchmark_min_mean": None},
        "irl": {"algo": algo, "num_trajectories": 100, "epochs": 100, "learning_rate": 0.2,
                "learning_decay": 0.97, "paper_timesteps_per_epoch": 100000, "gamma": 0.99, "n_envs": 4,
                "batch_size": 64, "net_arch": [64, 64]},
        "features": {},
        "paper_results": {},
    }
