"""The IRL policy learner, PPO or SAC (the task table's `irl.algo`), built from the task table.

Table I values (``algo``, ``gamma``, ``n_envs``, ``batch_size``, ``net_arch``) and the per-task SB3
arguments Table I does not give (``learner_kwargs``, ``policy_learning_rate``) come from the ``irl``
section of ``data/tasks.json``; a task without them gets the per-algorithm defaults here. Every field
can be overridden.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecNormalize

from feature4irl_ros.core.obs_stats import OBS_STATS_FILE, load_obs_stats_into
from feature4irl_ros.core.reward_wrapper import FeatureFunction, LearnedRewardVecEnv
from feature4irl_ros.core.tasks import make_condition_env, task_settings
from feature4irl_ros.errors import InputError

if TYPE_CHECKING:
    from feature4irl_ros.core.perturbation import Condition

ALGORITHMS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC}
RETRAIN_MODES = ("warm", "fresh")

# Defaults for tasks whose table entry gives no learner_kwargs. PPO rollouts are short so one IRL epoch of ~1e4
# steps holds several policy updates (SB3's n_steps=2048 x 8 envs would exceed a whole epoch).
_ALGO_DEFAULTS: dict[str, dict[str, Any]] = {
    "ppo": {"policy_learning_rate": 1e-3, "algo_kwargs": {"n_steps": 64, "n_epochs": 10, "gae_lambda": 0.8,
                                                          "ent_coef": 0.0}},
    "sac": {"policy_learning_rate": 1e-3, "algo_kwargs": {"buffer_size": 100_000, "learning_starts": 1000,
                                                          "train_freq": 1, "gradient_steps": 1}},
}


class LearnerConfigError(InputError):
    """A learner setting that cannot work for this env (wrong algo for the action space, bad value)."""


@dataclass(frozen=True)
class LearnerConfig:
    """Hyperparameters of the IRL policy learner.

    ``algo_kwargs`` go to the SB3 constructor unchanged (e.g. ``n_steps``, ``ent_coef``, ``buffer_size``);
    their ``policy_kwargs`` (``activation_fn`` by name, ``log_std_init``, ...) join ``net_arch``.
    ``retrain``: ``"warm"`` continues one policy over epochs, ``"fresh"`` starts a new one each epoch.
    ``normalize_observations``: the policy sees observations scaled by SB3's ``VecNormalize`` running
    mean and variance (the rewards stay as they are); the statistics travel with the policy.
    """

    algo: str = "ppo"
    n_envs: int = 4
    gamma: float = 0.99
    batch_size: int = 64
    net_arch: tuple[int, ...] = (64, 64)
    policy_learning_rate: float = 1e-3
    timesteps_per_epoch: int = 10_000
    retrain: str = "warm"
    normalize_observations: bool = False
    algo_kwargs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.algo not in ALGORITHMS:
            raise LearnerConfigError(f"unknown learner algo '{self.algo}': choose one of {', '.join(ALGORITHMS)}")
        if self.retrain not in RETRAIN_MODES:
            raise LearnerConfigError(f"unknown retrain mode '{self.retrain}': choose one of {', '.join(RETRAIN_MODES)}")
        for name in ("n_envs", "batch_size", "timesteps_per_epoch"):
            if int(getattr(self, name)) < 1:
                raise LearnerConfigError(f"learner {name} must be >= 1, got {getattr(self, name)}")
        if not isinstance(self.normalize_observations, bool):
            raise LearnerConfigError(f"learner normalize_observations must be true or false, got "
                                     f"{self.normalize_observations!r}")
        object.__setattr__(self, "net_arch", tuple(int(n) for n in self.net_arch))
        object.__setattr__(self, "algo_kwargs", dict(self.algo_kwargs))

    @classmethod
    def from_task(cls, env_id: str, **overrides: Any) -> LearnerConfig:
        """Table I values for ``env_id`` + algorithm defaults, then ``overrides`` (any field).

        ``algo_kwargs``: the algorithm defaults, then the task's ``learner_kwargs``, then the overrides
        (merged, not replaced).
        """
        irl = task_settings(env_id)["irl"]
        algo = str(overrides.get("algo", irl.get("algo", "ppo")))
        if algo not in _ALGO_DEFAULTS:
            raise LearnerConfigError(f"unknown learner algo '{algo}': choose one of {', '.join(ALGORITHMS)}")
        defaults = _ALGO_DEFAULTS[algo]
        values: dict[str, Any] = {
            "algo": algo,
            "n_envs": int(irl.get("n_envs", 4)),
            "gamma": float(irl.get("gamma", 0.99)),
            "batch_size": int(irl.get("batch_size", 64)),
            "net_arch": tuple(irl.get("net_arch", (64, 64))),
            "policy_learning_rate": float(irl.get("policy_learning_rate", defaults["policy_learning_rate"])),
            "normalize_observations": irl.get("normalize_observations", False),
            "algo_kwargs": {**defaults["algo_kwargs"], **dict(irl.get("learner_kwargs", {})),
                            **dict(overrides.pop("algo_kwargs", {}) or {})},
        }
        unknown = set(overrides) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise LearnerConfigError(f"unknown learner setting(s) {sorted(unknown)}: valid are "
                                     f"{[f.name for f in dataclasses.fields(cls)]}")
        values.update(overrides)
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (stored in checkpoints so a resume can check it continues the same run)."""
        data = dataclasses.asdict(self)
        data["net_arch"] = list(self.net_arch)
        data["algo_kwargs"] = dict(self.algo_kwargs)
        return data


def check_algo_fits(config: LearnerConfig, action_space: gym.Space) -> None:
    """PPO takes ``Discrete`` or ``Box`` actions (the MuJoCo robots use it: SAC is slow here), SAC ``Box`` only."""
    discrete = isinstance(action_space, gym.spaces.Discrete)
    if config.algo == "sac" and discrete:
        raise LearnerConfigError(f"SAC needs continuous (Box) actions but the env has {action_space}: use algo='ppo'")
    if not isinstance(action_space, gym.spaces.Discrete | gym.spaces.Box):
        raise LearnerConfigError(f"the learners take Discrete or Box actions, the env has {action_space}")


def make_reward_venv(env_id: str, features: FeatureFunction, theta: np.ndarray, *, n_envs: int,
                     normalize_reward: bool = True, condition: Condition | None = None) -> LearnedRewardVecEnv:
    """``n_envs`` in-process copies of ``env_id`` (in ``condition``; None: nominal) whose reward is the
    learned one (seed them with ``.seed``)."""
    return LearnedRewardVecEnv(make_true_reward_venv(env_id, n_envs=n_envs, condition=condition), features, theta,
                               normalize=normalize_reward)


def make_true_reward_venv(env_id: str, *, n_envs: int, condition: Condition | None = None) -> DummyVecEnv:
    """``n_envs`` in-process copies of ``env_id`` in ``condition`` with the env's own reward (the ceiling's)."""
    return DummyVecEnv([lambda: make_condition_env(env_id, condition) for _ in range(n_envs)])


def with_observation_normalization(config: LearnerConfig, venv: VecEnv) -> VecEnv:
    """``venv`` wrapped in ``VecNormalize`` (observations only) when ``config.normalize_observations``.

    Wrap outermost: the learned reward and the episode recorder inside it see the raw observations.
    """
    if not config.normalize_observations:
        return venv
    return VecNormalize(venv, norm_obs=True, norm_reward=False, gamma=config.gamma)


def _require_wrapped(config: LearnerConfig, venv: VecEnv) -> None:
    if config.normalize_observations and not isinstance(venv, VecNormalize):
        raise LearnerConfigError("normalize_observations is set but the learner's env is not wrapped: build it "
                                 "with with_observation_normalization")


def build_learner(config: LearnerConfig, venv: VecEnv, *, seed: int) -> BaseAlgorithm:
    """A new SB3 model on ``venv`` (CPU, seeded, silent); ``venv`` is already wrapped by
    :func:`with_observation_normalization`."""
    from feature4irl_ros.core.sb3_settings import policy_kwargs_from_json

    check_algo_fits(config, venv.action_space)
    _require_wrapped(config, venv)
    algo_kwargs = dict(config.algo_kwargs)
    policy_kwargs = {"net_arch": list(config.net_arch),
                     **policy_kwargs_from_json(dict(algo_kwargs.pop("policy_kwargs", None) or {}))}
    kwargs: dict[str, Any] = {"gamma": config.gamma, "batch_size": config.batch_size,
                              "learning_rate": config.policy_learning_rate, "policy_kwargs": policy_kwargs,
                              **algo_kwargs}
    return ALGORITHMS[config.algo]("MlpPolicy", venv, seed=seed, verbose=0, device="cpu", **kwargs)


def load_learner(config: LearnerConfig, path: str, venv: VecEnv) -> BaseAlgorithm:
    """Reload a policy zip written by ``model.save`` (a pickle inside: only checkpoints this run wrote),
    and, when the config normalises observations, the statistics saved beside it into ``venv``."""
    model = ALGORITHMS[config.algo].load(path, env=venv, device="cpu")
    _require_wrapped(config, venv)
    if config.normalize_observations:
        load_obs_stats_into(venv, Path(path).with_name(OBS_STATS_FILE))
    return model

