"""The paper's feature-set baselines, selectable by name (Sec. V-A), built with ``FeatureSet.from_names``.

- ``linear``: the raw state entries s0..s(d-1);
- ``all``: every polynomial candidate of the given degree;
- ``random``: a seeded draw from the candidates, as many as the proposed set has;
- ``hand-picked``, ``paper-proposed``, ``paper-random``: the authors' published lists (task table);
- ``proposed``: the automated selection (:func:`feature4irl_ros.core.selection.select_features`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from feature4irl_ros.core.bases import PolynomialBasis
from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.core.selection import SelectionConfig, select_features
from feature4irl_ros.core.tasks import make_env, task_settings
from feature4irl_ros.errors import InputError

BASELINES = ("linear", "all", "random", "hand-picked", "proposed", "paper-proposed", "paper-random")
_TABLE_LISTS = ("hand-picked", "paper-proposed", "paper-random")


class BaselineError(InputError):
    """A baseline that cannot be built for this task (unknown name, missing list, no demos)."""


def state_dim_of(env_id: str, demos: Demonstrations | None = None) -> int:
    """The task's state size: the demonstrations' when given, else the env's flat observation size."""
    if demos is not None:
        return demos.state_dim
    env = make_env(env_id)
    try:
        shape = env.observation_space.shape
    finally:
        env.close()
    if not shape or len(shape) != 1:
        raise BaselineError(f"{env_id} has observation space of shape {shape}: baselines need flat vector states")
    return int(shape[0])


def candidate_names(state_dim: int, *, degree: int = 2, include_constant: bool = False) -> tuple[str, ...]:
    """Names of all polynomial candidates (``s<i>``, ``s<i>^2``, ``s<i>*s<j>``, optionally ``1``)."""
    return tuple(PolynomialBasis.full(state_dim, degree, include_constant).names())


def baseline_feature_set(name: str, env_id: str, *, demos: Demonstrations | None = None, seed: int = 0,
                         proposed: FeatureSet | None = None, selection: SelectionConfig | None = None) -> FeatureSet:
    """The feature set called ``name`` for ``env_id``.

    ``proposed`` (or ``demos`` to run the selection with ``selection``, its seed replaced by ``seed``) is
    needed by ``proposed`` and ``random`` (which draws as many features as the proposed set has).
    ``selection`` defaults to the task table's settings (:meth:`SelectionConfig.for_task`).
    ``all`` and ``random`` draw from the polynomial candidates of ``selection``'s degree.
    """
    if name not in BASELINES:
        raise BaselineError(f"unknown baseline '{name}': choose one of {', '.join(BASELINES)}")
    config = dataclasses.replace(selection or SelectionConfig.for_task(env_id), seed=seed)
    settings = task_settings(env_id)
    d = state_dim_of(env_id, demos)
    state_names = tuple(settings.get("state_names") or ())
    state_names = state_names if len(state_names) == d else ()
    if name in _TABLE_LISTS:
        names = settings.get("features", {}).get(name)
        if not names:
            raise BaselineError(f"the task table has no '{name}' list for {env_id}: add one under 'features' "
                                "in data/tasks.json or pick another baseline")
        return FeatureSet.from_names(names, state_dim=d, env_id=env_id, state_names=state_names)
    if name == "linear":
        return FeatureSet.from_names([f"s{i}" for i in range(d)], state_dim=d, env_id=env_id, state_names=state_names)
    pool = candidate_names(d, degree=config.degree, include_constant=config.include_constant)
    if name == "all":
        return FeatureSet.from_names(pool, state_dim=d, env_id=env_id, state_names=state_names)
    if proposed is None:
        if demos is None:
            raise BaselineError(f"baseline '{name}' needs the proposed feature set or demonstrations to select it")
        proposed = select_features(demos, config)
    if name == "proposed":
        return proposed
    rng = np.random.default_rng(seed)
    picked = rng.choice(len(pool), size=min(len(proposed.names), len(pool)), replace=False)
    return FeatureSet.from_names([pool[i] for i in picked], state_dim=d, env_id=env_id, state_names=state_names)
