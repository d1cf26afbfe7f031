"""A feature set selected on one state layout (e.g. a robot's JointState) evaluated on an env's observation.

A JointState bag names its entries ``<joint>.position`` / ``<joint>.velocity``; the task table names
the env's observation entries the same way (``state_names``). :func:`map_onto_observation` finds each
state entry the features use in the observation by name, so the learned reward is a function of the
joint state. Entries the chosen features never read may be missing from the observation (e.g. a
robot's absolute x position, which gymnasium's locomotion tasks leave out).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.core.reward_wrapper import FeatureFunction
from feature4irl_ros.errors import InputError


class StateMapError(InputError):
    """The feature set's state names cannot be found in the env's observation."""


def used_state_entries(feature_set: FeatureSet, *, probes: int = 3, seed: int = 0) -> tuple[int, ...]:
    """Indices of the state entries that change at least one chosen feature (found by probing φ)."""
    rng = np.random.default_rng(seed)
    base = rng.normal(size=(probes, feature_set.state_dim))
    reference = feature_set(base)
    used = []
    for entry in range(feature_set.state_dim):
        moved = base.copy()
        moved[:, entry] += 1.0 + np.abs(moved[:, entry])
        if not np.allclose(feature_set(moved), reference, rtol=0.0, atol=0.0):
            used.append(entry)
    return tuple(used)


class ObservationFeatures:
    """φ of ``feature_set`` on ``(N, len(observation_names))`` observations; shape ``(N, k)``."""

    def __init__(self, feature_set: FeatureSet, source: NDArray[np.int64], observation_dim: int) -> None:
        self.feature_set = feature_set
        self._source = source  # per feature-set state entry: its observation index, or -1 (unused)
        self._observation_dim = observation_dim

    @property
    def names(self) -> tuple[str, ...]:
        return self.feature_set.readable_names

    @property
    def state_dim(self) -> int:
        return self._observation_dim

    @property
    def id(self) -> str:
        return self.feature_set.id

    def __call__(self, states: NDArray[Any]) -> NDArray[np.float64]:
        """``(N, observation size)`` observations -> ``(N, k)`` features."""
        obs = np.atleast_2d(np.asarray(states, dtype=np.float64))
        if obs.shape[1] != self._observation_dim:
            raise StateMapError(f"observations have {obs.shape[1]} entries, the env's observation has "
                                f"{self._observation_dim}")
        states = np.zeros((obs.shape[0], self.feature_set.state_dim))
        present = self._source >= 0
        states[:, present] = obs[:, self._source[present]]
        return self.feature_set(states)


def map_onto_observation(feature_set: FeatureSet, observation_names: Sequence[str], *,
                         env_id: str = "the env") -> ObservationFeatures:
    """The features of ``feature_set`` as a function of an observation whose entries are ``observation_names``.

    Raises StateMapError naming both name sets when a used entry is not in the observation.
    """
    index = {name: i for i, name in enumerate(observation_names)}
    source = np.array([index.get(name, -1) for name in feature_set.state_names], dtype=np.int64)
    missing = [feature_set.state_names[i] for i in used_state_entries(feature_set) if source[i] < 0]
    if missing:
        raise StateMapError(
            f"the feature set uses state entries {missing} that {env_id}'s observation does not have. "
            f"Feature-set states: {list(feature_set.state_names)}; observation: {list(observation_names)}. "
            "Record the bag from the matching robot/env, or name the observation entries in the task table's "
            "state_names like the bag's (<joint>.position, <joint>.velocity)")
    return ObservationFeatures(feature_set, source, len(observation_names))


def demonstrations_on_observation(demos: Demonstrations, observation_names: Sequence[str], *,
                                  env_id: str = "the env") -> Demonstrations:
    """``demos`` with their state columns picked and ordered as ``observation_names`` (by name)."""
    index = {name: i for i, name in enumerate(demos.state_names)}
    missing = [name for name in observation_names if name not in index]
    if missing:
        raise StateMapError(
            f"{env_id}'s observation entries {missing} are not in the demonstrations' states. "
            f"Demonstration states: {list(demos.state_names)}; observation: {list(observation_names)}. "
            "Record the bag from the matching robot/env (its JointState must name the same joints)")
    columns = [index[name] for name in observation_names]
    return Demonstrations.from_columns(
        demos.states[:, columns], demos.offsets,
        actions=[e.actions for e in demos], rewards=[e.rewards for e in demos],
        terminated=[e.terminated for e in demos], truncated=[e.truncated for e in demos],
        episode_metadata=[e.metadata for e in demos], state_names=tuple(observation_names),
        env_id=demos.env_id or env_id, metadata=demos.metadata)


def restrict_to_entries(demos: Demonstrations, entries: Sequence[str]) -> Demonstrations:
    """``demos`` with only the named state columns (in that order), so selection builds candidates from
    them alone (e.g. the joint entries a learner's env observes; a JointState also has the absolute x)."""
    index = {name: i for i, name in enumerate(demos.state_names)}
    unknown = [name for name in entries if name not in index]
    if unknown:
        raise StateMapError(f"state entries {unknown} are not in the demonstrations' states "
                            f"{list(demos.state_names)}: name entries of the bag's state topic")
    return demonstrations_on_observation(demos, entries)


def fit_to_observation(feature_set: FeatureSet, demos: Demonstrations, env_id: str,
                       observation_names: Sequence[str]) -> tuple[FeatureFunction, Demonstrations]:
    """Features and demonstrations in the layout of ``env_id``'s observation (entries ``observation_names``).

    Unchanged when the feature set's states are the observation already (same names, or unnamed with
    the same size) or the set was selected for another task (the IRL loop then reports the mismatch);
    otherwise both are mapped by name (a JointState bag: ``<joint>.position`` ...).
    """
    names, observation = tuple(feature_set.state_names), tuple(observation_names)
    generic = tuple(f"s{i}" for i in range(feature_set.state_dim))
    other_task = bool(feature_set.env_id) and feature_set.env_id != env_id
    if not observation or other_task or (names == generic and feature_set.state_dim == len(observation)):
        return feature_set, demos
    if names == observation:  # e.g. selected from a joint state restricted to the observed entries
        wider = set(observation) < set(demos.state_names)
        return feature_set, demonstrations_on_observation(demos, observation, env_id=env_id) if wider else demos
    return (map_onto_observation(feature_set, observation, env_id=env_id),
            demonstrations_on_observation(demos, observation, env_id=env_id))
