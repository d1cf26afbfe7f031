"""Frozen observation-normalisation statistics: the JSON file beside a policy, and applying them.

One format for experts (``train-expert``) and IRL/transfer learners (``normalize_observations``):
``obs_rms.json`` = ``{"mean": [d], "var": [d], "clip_obs": c, "epsilon": e[, "count": n]}``. A policy
trained behind SB3's ``VecNormalize`` acts on ``clip((obs - mean) / sqrt(var + epsilon), ±clip_obs)``.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from feature4irl_ros.errors import InputError, MissingFileError

OBS_STATS_FILE = "obs_rms.json"


@dataclass
class ObsStats:
    """Frozen observation-normalisation statistics: ``mean`` and ``var`` of shape ``(d,)``."""

    mean: NDArray[np.float64]
    var: NDArray[np.float64]


def write_obs_stats(path: Path, mean: Any, var: Any, *, clip_obs: float, epsilon: float,
                    count: float | None = None) -> None:
    """Writes the statistics as JSON (exact float round trip, nothing to unpickle)."""
    stats: dict[str, Any] = {"mean": np.asarray(mean, dtype=np.float64).tolist(),
                             "var": np.asarray(var, dtype=np.float64).tolist(),
                             "clip_obs": float(clip_obs), "epsilon": float(epsilon)}
    if count is not None:
        stats["count"] = float(count)  # lets a resumed run continue the running statistics
    path.write_text(json.dumps(stats, indent=1) + "\n")


def scale_observations(obs: NDArray[np.float64], mean: NDArray[np.float64], var: NDArray[np.float64], *,
                       epsilon: float, clip_obs: float) -> NDArray[np.float64]:
    """``clip((obs - mean) / sqrt(var + epsilon), ±clip_obs)``, VecNormalize's scaling: (N, d) -> (N, d)."""
    return np.clip((np.asarray(obs, dtype=np.float64) - mean) / np.sqrt(var + epsilon), -clip_obs, clip_obs)


def check_stats(source: str, mean: Any, var: Any, shape: tuple[int, ...] | None, *, fix: str) -> None:
    """Raises InputError (naming ``source`` and ``fix``) unless mean and var are finite, var >= 0, and
    both shaped like the observations (``shape``)."""
    mean, var = np.asarray(mean, dtype=np.float64), np.asarray(var, dtype=np.float64)
    if shape is None or mean.shape != shape or var.shape != shape or not np.all(np.isfinite(mean)) \
            or not np.all(np.isfinite(var)) or np.any(var < 0):
        raise InputError(f"observation statistics '{source}' need finite mean and var >= 0 of shape {shape}, got "
                         f"mean {mean.shape}, var {var.shape}: {fix}")


def save_vec_normalize_stats(venv: Any, directory: Path) -> None:
    """``directory/obs_rms.json`` from a ``VecNormalize`` env's current observation statistics."""
    rms = venv.obs_rms
    write_obs_stats(directory / OBS_STATS_FILE, rms.mean, rms.var, clip_obs=venv.clip_obs, epsilon=venv.epsilon,
                    count=rms.count)


def load_obs_stats_into(venv: Any, path: Path) -> None:
    """Restores a ``VecNormalize`` env's observation statistics from ``path`` (written by
    :func:`save_vec_normalize_stats`); a missing, unreadable or wrongly shaped file is an InputError."""
    if not path.is_file():
        raise MissingFileError(f"observation statistics '{path}' not found: the checkpoint was written without "
                               "them or is damaged; delete its epoch to resume from the one before")
    try:
        stats = json.loads(path.read_text())
        mean = np.asarray(stats["mean"], dtype=np.float64)
        var = np.asarray(stats["var"], dtype=np.float64)
        count = float(stats.get("count", 1.0))
    except (ValueError, KeyError, TypeError) as error:
        raise InputError(f"observation statistics '{path}' are unreadable ({error}): delete the checkpoint's "
                         "epoch to resume from the one before") from error
    check_stats(str(path), mean, var, venv.obs_rms.mean.shape, fix="they belong to another env or are damaged")
    venv.obs_rms.mean, venv.obs_rms.var, venv.obs_rms.count = mean, var, count


def frozen_normalizer(model: Any) -> Callable[[NDArray[np.float64]], NDArray[np.float64]] | None:
    """The observation scaling a model trained behind ``VecNormalize`` acts on, frozen now (later
    training does not change it); None when the model's env does not normalise observations."""
    get_env = getattr(model, "get_vec_normalize_env", None)
    venv = get_env() if get_env is not None else None
    if venv is None or not venv.norm_obs:
        return None
    mean, var = np.array(venv.obs_rms.mean, dtype=np.float64), np.array(venv.obs_rms.var, dtype=np.float64)
    return partial(scale_observations, mean=mean, var=var, epsilon=float(venv.epsilon), clip_obs=float(venv.clip_obs))


def snapshot(venv: Any) -> Any:
    """A copy of a ``VecNormalize`` env's observation statistics (None for another env)."""
    return copy.deepcopy(venv.obs_rms) if getattr(venv, "norm_obs", False) else None


def restore(venv: Any, stats: Any) -> None:
    """Puts statistics taken by :func:`snapshot` back into ``venv`` (nothing when ``stats`` is None)."""
    if stats is not None:
        venv.obs_rms = copy.deepcopy(stats)
