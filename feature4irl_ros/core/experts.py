"""Expert policies trained on the true reward, and in-process demonstration rollouts.

An expert is an SB3 model (PPO or SAC, per the task table's ``expert`` section) plus, when the task
uses observation normalisation, the frozen ``VecNormalize`` statistics applied whenever it acts.
SB3 ``.zip`` files contain pickles: :meth:`ExpertPolicy.load` only loads a path it is given
explicitly and, when an expected SHA-256 is given, verifies it before unpickling anything.
"""

from __future__ import annotations

import hashlib
import io
import json
import re
import sys
import time
import zipfile
from functools import partial
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.core.evaluation import Policy, collect_episodes, evaluate_policy
from feature4irl_ros.core.obs_stats import OBS_STATS_FILE, ObsStats, check_stats, scale_observations, write_obs_stats
from feature4irl_ros.core.tasks import task_settings
from feature4irl_ros.errors import InputError, MissingFileError

ALGORITHMS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC}
# Saved-model attributes that depend on the wall clock (start time, Monitor episode times): left out so
# that the same seed gives the same policy.zip bytes.
NONDETERMINISTIC_SAVE_PARAMS = ("start_time", "ep_info_buffer", "ep_success_buffer")
# Zip entries SB3 writes that describe the machine, not the policy (kept in stats.json instead).
MACHINE_ZIP_ENTRIES = ("system_info.txt",)
FIXED_ZIP_TIME = (1980, 1, 1, 0, 0, 0)
_MEMORY_ADDRESS = re.compile(rb" at 0x[0-9a-f]+")


def sha256_of(path: Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def folder_checksums(folder: Path) -> dict[str, str]:
    """SHA-256 of every file directly in ``folder``, by file name."""
    return {p.name: sha256_of(p) for p in sorted(folder.iterdir()) if p.is_file()}


def _schedule(value: Any) -> Any:
    """rl-zoo style ``"lin_0.001"`` → linear schedule from 0.001 to 0; numbers pass through.

    A module-level class (not a closure) so the saved model pickles it by reference, not by value with
    this file's absolute path inside.
    """
    if isinstance(value, str) and value.startswith("lin_"):
        return LinearToZero(float(value[4:]))
    return value


class LinearToZero:
    """SB3 schedule ``progress_remaining · start`` (1 → 0 over training), rl-zoo's ``lin_<start>``.

    Computed exactly as rl-zoo's closure does (SB3's ``LinearSchedule`` rounds differently, which
    changes the trained weights).
    """

    def __init__(self, start: float) -> None:
        self.start = float(start)

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.start

    def __repr__(self) -> str:
        return f"LinearToZero({self.start})"


def save_model_reproducibly(model: BaseAlgorithm, path: Path) -> None:
    """``model.save`` whose bytes depend only on the model: fixed entry times, no wall-clock fields.

    SB3 stamps every zip entry with the current time and stores the training start time, Monitor
    episode times and a machine description; those are dropped or fixed here. Written atomically.
    """
    buffer = io.BytesIO()
    model.save(buffer, exclude=list(NONDETERMINISTIC_SAVE_PARAMS))
    tmp = path.with_name(path.name + ".tmp")
    with zipfile.ZipFile(io.BytesIO(buffer.getvalue())) as source, \
            zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as target:
        for info in source.infolist():
            if info.filename in MACHINE_ZIP_ENTRIES:
                continue
            entry = zipfile.ZipInfo(info.filename, date_time=FIXED_ZIP_TIME)
            entry.compress_type = zipfile.ZIP_DEFLATED
            entry.external_attr = 0o644 << 16
            content = source.read(info.filename)
            if info.filename == "data":
                # SB3 adds reprs of classes beside their pickles for reading; their memory addresses
                # vary per process and are never loaded.
                content = _MEMORY_ADDRESS.sub(b" at 0x0", content)
            target.writestr(entry, content)
    tmp.replace(path)


class ExpertPolicy:
    """An SB3 policy with optional frozen observation normalisation.

    ``act(obs)`` takes ``(N, d)`` raw observations and returns ``(N,)`` discrete or ``(N, m)`` continuous actions.
    """

    def __init__(self, model: BaseAlgorithm, obs_rms: Any | None = None, clip_obs: float = 10.0,
                 epsilon: float = 1e-8) -> None:
        self.model = model
        self.obs_rms = obs_rms
        self.clip_obs = clip_obs
        self.epsilon = epsilon

    @property
    def observation_space(self) -> gym.Space:
        space = self.model.observation_space
        assert space is not None
        return space

    @property
    def action_space(self) -> gym.Space:
        space = self.model.action_space
        assert space is not None
        return space

    def normalize(self, obs: NDArray[np.float64]) -> NDArray[np.float64]:
        if self.obs_rms is None:
            return obs
        return scale_observations(obs, self.obs_rms.mean, self.obs_rms.var, epsilon=self.epsilon,
                                  clip_obs=self.clip_obs)

    def act(self, obs: NDArray[np.float64], *, deterministic: bool = True) -> NDArray[Any]:
        actions, _ = self.model.predict(self.normalize(np.asarray(obs, dtype=np.float64)), deterministic=deterministic)
        return np.asarray(actions)

    def save(self, directory: Path) -> Path:
        """Writes ``policy.zip`` (+ ``obs_rms.json``) into ``directory``; returns the zip path.

        Same model, same bytes (:func:`save_model_reproducibly`); the normalisation statistics are JSON
        (exact float round trip), so nothing beside the policy needs unpickling.
        """
        directory.mkdir(parents=True, exist_ok=True)
        save_model_reproducibly(self.model, directory / "policy.zip")
        if self.obs_rms is not None:
            write_obs_stats(directory / OBS_STATS_FILE, self.obs_rms.mean, self.obs_rms.var, clip_obs=self.clip_obs,
                            epsilon=self.epsilon)
        return directory / "policy.zip"

    @classmethod
    def load(cls, policy_path: Path | str, *, algo: str = "auto", expected_sha256: str | None = None,
             obs_rms_path: Path | str | None = None) -> ExpertPolicy:
        """Loads an SB3 zip from an explicit path (pickle inside: only load files you trust).

        ``obs_rms_path`` (JSON written by :meth:`save`) defaults to ``obs_rms.json`` beside the zip when
        that file exists.
        """
        path = Path(policy_path)
        if not path.is_file():
            raise MissingFileError(f"policy file '{path}' not found: pass the path of an SB3 .zip policy")
        if expected_sha256 and sha256_of(path) != expected_sha256.lower():
            raise InputError(f"policy file '{path}' has SHA-256 {sha256_of(path)}, expected {expected_sha256}: "
                             "the file changed or is not the one you meant; refusing to unpickle it")
        model = _load_model(path, algo)
        rms_path = Path(obs_rms_path) if obs_rms_path else path.with_name(OBS_STATS_FILE)
        if not rms_path.is_file():
            if obs_rms_path:
                raise MissingFileError(f"observation statistics '{rms_path}' not found: pass the {OBS_STATS_FILE} "
                                        "written beside the policy by train-expert")
            return cls(model)
        try:
            stats = json.loads(rms_path.read_text())
            obs_rms = ObsStats(np.asarray(stats["mean"], dtype=np.float64), np.asarray(stats["var"], dtype=np.float64))
        except (ValueError, KeyError, TypeError) as error:
            raise InputError(f"observation statistics '{rms_path}' are unreadable ({error}): regenerate them with "
                             "feature4irl train-expert") from error
        policy = cls(model, obs_rms, float(stats.get("clip_obs", 10.0)), float(stats.get("epsilon", 1e-8)))
        policy.check_obs_stats(str(rms_path))
        return policy

    def check_obs_stats(self, source: str) -> None:
        """Raises ValueError unless the observation statistics (from ``source``, named in the message)
        are finite, var >= 0, and shaped like the policy's observations."""
        if self.obs_rms is None:
            return
        space = self.model.observation_space
        check_stats(source, self.obs_rms.mean, self.obs_rms.var, space.shape if space is not None else None,
                    fix=f"pass the {OBS_STATS_FILE} or VecNormalize file written with this policy")


def _load_model(path: Path, algo: str) -> BaseAlgorithm:
    names = [algo] if algo != "auto" else list(ALGORITHMS)
    errors = []
    for name in names:
        if name not in ALGORITHMS:
            raise InputError(f"unknown algo '{name}': choose one of auto, {', '.join(ALGORITHMS)}")
        try:
            return ALGORITHMS[name].load(path, device="cpu")
        except Exception as error:  # SB3 raises various types for a zip of another algorithm
            errors.append(f"{name}: {error}")
    raise InputError(f"'{path}' is not a loadable SB3 policy ({'; '.join(errors)})")


def train_expert(env_id: str, *, seed: int = 0, total_timesteps: int | None = None, progress: bool = False,
                 overrides: dict[str, Any] | None = None, progress_every_s: float = 30.0,
                 checkpoint_dir: Path | None = None, checkpoint_every: int = 0) -> ExpertPolicy:
    """Trains PPO/SAC on the true reward with the task table's ``expert`` hyperparameters.

    ``progress``: SB3's progress bar; otherwise a progress line on stderr every ``progress_every_s``
    seconds (0 = silent). With ``checkpoint_dir``, the policy so far is saved as
    ``checkpoint_dir/steps-<N>/`` every ``checkpoint_every`` env steps (0 = never) and as
    ``checkpoint_dir/interrupted-<N>/`` when Ctrl-C stops the training (the KeyboardInterrupt is re-raised).
    Saving reads the model only, so checkpoints do not change the trained weights.
    """
    import torch

    from feature4irl_ros.core.sb3_settings import ProgressLine, policy_kwargs_from_json

    torch.set_num_threads(1)
    settings = task_settings(env_id)["expert"]
    hyper = {**settings.get("hyperparams", {}), **(overrides or {})}
    n_envs = int(hyper.pop("n_envs", 1))
    algo = settings["algo"]
    venv = make_vec_env(env_id, n_envs=n_envs, seed=seed)
    if settings.get("normalize"):
        venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=float(hyper.get("gamma", 0.99)))
    kwargs = {key: _schedule(value) for key, value in hyper.items()}
    if "policy_kwargs" in kwargs:
        kwargs["policy_kwargs"] = policy_kwargs_from_json(kwargs["policy_kwargs"])
    model = ALGORITHMS[algo]("MlpPolicy", venv, seed=seed, verbose=0, device="cpu", **kwargs)
    steps = int(total_timesteps or settings["total_timesteps"])
    callbacks: list[BaseCallback] = []
    if progress_every_s > 0 and not progress:
        callbacks.append(ProgressLine(f"train-expert {env_id}", steps, every_s=progress_every_s))
    if checkpoint_dir is not None and checkpoint_every > 0:
        callbacks.append(ExpertCheckpoint(venv, checkpoint_dir, checkpoint_every))
    try:
        model.learn(total_timesteps=steps, progress_bar=progress, callback=CallbackList(callbacks))
    except KeyboardInterrupt:
        if checkpoint_dir is not None:
            folder = checkpoint_dir / f"interrupted-{model.num_timesteps}"
            _expert_of(model, venv).save(folder)
            print(f"[train-expert {env_id}] interrupted at {model.num_timesteps:,} steps; the policy so far is in "
                  f"{folder}", file=sys.stderr, flush=True)
        raise
    return _expert_of(model, venv)


def _expert_of(model: BaseAlgorithm, venv: Any) -> ExpertPolicy:
    """The model as an :class:`ExpertPolicy`, with a snapshot of ``venv``'s normalisation statistics."""
    if not isinstance(venv, VecNormalize):
        return ExpertPolicy(model)
    rms: Any = venv.obs_rms  # one RunningMeanStd for a Box observation space
    stats = ObsStats(np.array(rms.mean, dtype=np.float64), np.array(rms.var, dtype=np.float64))
    return ExpertPolicy(model, stats, venv.clip_obs)


class ExpertCheckpoint(BaseCallback):
    """Saves the policy so far (+ normalisation statistics) as ``folder/steps-<N>/`` every ``every`` env steps.

    Not SB3's ``CheckpointCallback``: that one pickles the VecNormalize wrapper, and a checkpoint here must be
    an :meth:`ExpertPolicy.save` folder (reproducible zip + ``obs_rms.json``) that :meth:`ExpertPolicy.load` reads.
    """

    def __init__(self, venv: Any, folder: Path, every: int) -> None:
        super().__init__()
        self.venv, self.folder, self.every = venv, Path(folder), int(every)
        self._next = self.every

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.every
            _expert_of(self.model, self.venv).save(self.folder / f"steps-{self.num_timesteps}")
        return True


def rollout_demonstrations(policy: ExpertPolicy | Policy, env_id: str, *, n_episodes: int, seed: int,
                           deterministic: bool = False, batch: int = 16) -> Demonstrations:
    """Demonstrations by the recording convention: reset seeds ``seed, seed+1, ...`` (as the simulator node
    uses them), ``batch`` episodes side by side, stochastic actions from torch's generator seeded with
    ``seed``; :func:`~feature4irl_ros.core.evaluation.collect_episodes` runs them."""
    if n_episodes < 1:
        raise InputError(f"n_episodes must be >= 1, got {n_episodes}")
    act = partial(policy.act, deterministic=deterministic) if isinstance(policy, ExpertPolicy) else policy
    return collect_episodes(act, env_id, range(seed, seed + n_episodes), n_parallel=batch, torch_seed=seed)


def evaluate_expert(policy: ExpertPolicy, env_id: str, *, n_episodes: int = 100) -> NDArray[np.float64]:
    """``(n_episodes,)`` true returns of the deterministic expert on the held-out test seeds."""
    result, _ = evaluate_policy(partial(policy.act, deterministic=True), env_id, n_episodes=n_episodes,
                                n_parallel=16)
    return result.returns


def shipped_expert(env_id: str) -> ExpertPolicy:
    """The shipped expert of ``env_id`` (``bags/experts/<env_id>/``), its SHA-256 checked against its
    ``stats.json`` before anything is unpickled."""
    from feature4irl_ros.errors import MissingFileError
    from feature4irl_ros.locate import expert_dir

    folder = expert_dir(env_id)
    if not (folder / "stats.json").is_file():
        raise MissingFileError(f"no shipped expert for {env_id} in {folder}: train one with "
                               f"`feature4irl train-expert --env {env_id}`")
    stats = json.loads((folder / "stats.json").read_text())
    return ExpertPolicy.load(folder / "policy.zip", algo=stats["algo"], expected_sha256=shipped_expert_sha256(env_id))


def shipped_expert_sha256(env_id: str) -> str | None:
    """SHA-256 of the shipped expert's policy.zip as its ``stats.json`` records it (None: no shipped expert)."""
    from feature4irl_ros.locate import expert_dir

    stats = expert_dir(env_id) / "stats.json"
    return json.loads(stats.read_text()).get("sha256", {}).get("policy.zip") if stats.is_file() else None


def expert_cache_dir() -> Path:
    """``.cache/experts`` of the working folder (the checkout for an editable install); gitignored."""
    from feature4irl_ros.locate import work_dir

    return work_dir() / ".cache" / "experts"


def cached_expert(env_id: str, *, seed: int = 0, cache_dir: Path | None = None, progress: bool = False) -> ExpertPolicy:
    """A true-reward expert for ``env_id``, trained once and kept under ``.cache/experts/`` (gitignored)."""
    directory = (cache_dir or expert_cache_dir()) / f"{env_id}-seed{seed}"
    zip_path = directory / "policy.zip"
    if zip_path.is_file():
        return ExpertPolicy.load(zip_path, algo=task_settings(env_id)["expert"]["algo"])
    start = time.perf_counter()
    policy = train_expert(env_id, seed=seed, progress=progress)
    train_s = time.perf_counter() - start
    tmp = directory.with_name(directory.name + ".tmp")
    policy.save(tmp)
    returns = evaluate_expert(policy, env_id, n_episodes=20)
    (tmp / "stats.json").write_text(json.dumps({"env_id": env_id, "seed": seed, "train_s": train_s,
                                                "eval_episodes": 20, "mean": float(returns.mean()),
                                                "std": float(returns.std())}, indent=2))
    if directory.exists():  # another process won the race; use theirs
        return ExpertPolicy.load(zip_path)
    tmp.rename(directory)
    return ExpertPolicy.load(zip_path, algo=task_settings(env_id)["expert"]["algo"])

