"""Per-epoch IRL checkpoints, written atomically, and resume from the last complete one.

Layout of a run directory::

    run.json              what the run is (env, feature set, seed, configs); a resume must match it
    epoch_0003/           one complete epoch: state.json, policy.zip, rng.pkl (+ replay_buffer.pkl for SAC,
                          + obs_rms.json for a learner that normalises observations)
    latest                name of the newest complete epoch directory

An epoch directory is built under a temporary name and renamed into place (atomic on POSIX), so a
crash leaves either the old or the new epoch, never half of one. ``policy.zip``/``rng.pkl`` are
pickles: only load checkpoints this program wrote.
"""

from __future__ import annotations

import json
import os
import pickle
import random
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from feature4irl_ros.core.obs_stats import save_vec_normalize_stats
from feature4irl_ros.core.spec_compare import differing_keys, matches_with_defaults
from feature4irl_ros.errors import InputError


class CheckpointError(InputError):
    """A run directory that cannot be resumed (other run, damaged files); the message names the fix."""


def rng_state(model: BaseAlgorithm | None) -> dict[str, Any]:
    """Python, NumPy and torch global RNG states plus the model's action-space RNG."""
    state: dict[str, Any] = {"python": random.getstate(), "numpy": np.random.get_state(),
                             "torch": torch.get_rng_state()}
    if model is not None and model.action_space is not None:
        state["action_space"] = model.action_space.np_random.bit_generator.state
    return state


def restore_rng_state(state: dict[str, Any], model: BaseAlgorithm | None) -> None:
    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    torch.set_rng_state(state["torch"])
    if model is not None and "action_space" in state and model.action_space is not None:
        model.action_space.np_random.bit_generator.state = state["action_space"]


def _write_text_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as handle:
        handle.write(text)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def epoch_dir_name(epoch: int) -> str:
    return f"epoch_{epoch:04d}"


@dataclass(frozen=True)
class Checkpoint:
    """A loaded epoch: ``state`` (JSON dict), the policy path, RNG states, optional replay buffer path."""

    epoch: int
    state: dict[str, Any]
    policy_path: Path
    rng: dict[str, Any]
    replay_buffer_path: Path | None


class RunDirectory:
    """Reads and writes the checkpoints of one IRL run."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)

    def init(self, run_spec: dict[str, Any], *, resume: bool, defaults: dict[str, Any] | None = None) -> None:
        """Create the directory (``run.json``), or check a resumed run is the same run.

        ``defaults`` (shaped like ``run_spec``) lets a checkpoint written before a setting existed be
        resumed while that setting holds its default value.
        """
        self.path.mkdir(parents=True, exist_ok=True)
        spec_path = self.path / "run.json"
        text = json.dumps(run_spec, indent=2, sort_keys=True)
        if spec_path.exists():
            old = json.loads(spec_path.read_text())
            current = json.loads(text)
            known = json.loads(json.dumps(defaults or {}))
            if resume and not matches_with_defaults(old, current, known):
                changed = differing_keys(old, current, known)
                raise CheckpointError(f"run directory {self.path} holds a different run (differs in {changed}): "
                                      "resume with the same settings or use a new directory")
            if not resume and self.latest_epoch() is not None:
                raise CheckpointError(f"run directory {self.path} already has checkpoints: pass resume=True to "
                                      "continue it, or choose an empty directory")
        _write_text_atomic(spec_path, text)

    def latest_epoch(self) -> int | None:
        """Newest complete epoch, or None when there is none."""
        marker = self.path / "latest"
        if marker.exists():
            name = marker.read_text().strip()
            if (self.path / name / "state.json").exists():
                return int(name.split("_")[1])
        epochs = sorted(int(p.name.split("_")[1]) for p in self.path.glob("epoch_[0-9]*")
                        if (p / "state.json").exists())
        return epochs[-1] if epochs else None

    def save(self, epoch: int, state: dict[str, Any], model: BaseAlgorithm, *, save_replay_buffer: bool) -> Path:
        """Write epoch ``epoch`` atomically; returns its directory."""
        tmp = Path(tempfile.mkdtemp(dir=self.path, prefix=f".tmp-{epoch_dir_name(epoch)}-"))
        try:
            model.save(tmp / "policy.zip")
            normalizing = model.get_vec_normalize_env()
            if normalizing is not None:
                save_vec_normalize_stats(normalizing, tmp)
            if save_replay_buffer and isinstance(model, OffPolicyAlgorithm):
                model.save_replay_buffer(tmp / "replay_buffer.pkl")
            with open(tmp / "rng.pkl", "wb") as handle:
                pickle.dump(rng_state(model), handle)
            (tmp / "state.json").write_text(json.dumps(state, indent=2))
            final = self.path / epoch_dir_name(epoch)
            if final.exists():  # an epoch re-run after a resume from an earlier one
                shutil.rmtree(final)
            os.replace(tmp, final)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        _write_text_atomic(self.path / "latest", epoch_dir_name(epoch))
        return final

    def load(self, epoch: int | None = None) -> Checkpoint:
        """The given (default: newest complete) epoch."""
        epoch = self.latest_epoch() if epoch is None else epoch
        if epoch is None:
            raise CheckpointError(f"no complete epoch in {self.path}: start a new run instead of resuming")
        directory = self.path / epoch_dir_name(epoch)
        try:
            state = json.loads((directory / "state.json").read_text())
            with open(directory / "rng.pkl", "rb") as handle:
                rng = pickle.load(handle)
        except (OSError, json.JSONDecodeError, pickle.UnpicklingError) as error:
            raise CheckpointError(f"checkpoint {directory} is damaged ({error}): delete it to resume from the "
                                  "epoch before") from error
        replay = directory / "replay_buffer.pkl"
        return Checkpoint(epoch, state, directory / "policy.zip", rng, replay if replay.exists() else None)
