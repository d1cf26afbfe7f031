"""The learned reward r(s') = scale(θ) · θᵀφ(s') inside an SB3 vectorised env, computed in memory.

θ can be swapped between IRL epochs with :meth:`LearnedRewardVecEnv.set_theta` without rebuilding the
envs. The true environment reward is kept: every ``info`` carries ``true_reward`` and, at the end of
an episode, ``true_episode_return`` and ``learned_episode_return`` (labelled, never mixed).
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from feature4irl_ros.errors import InputError

FloatArray = NDArray[np.float64]


class RewardModelError(InputError):
    """A feature function or weight vector that does not fit the environment; the message names the fix."""


@runtime_checkable
class FeatureFunction(Protocol):
    """What the IRL loop needs from a feature set: ``φ: (N, d) states → (N, k) features``."""

    @property
    def names(self) -> tuple[str, ...]: ...

    @property
    def state_dim(self) -> int: ...

    @property
    def id(self) -> str: ...

    def __call__(self, states: np.ndarray) -> np.ndarray: ...


class _WrappedFeatures:
    """Holds the wrapped feature function ``base``; the state size is always the base's."""

    def __init__(self, features: FeatureFunction) -> None:
        self.base = features

    @property
    def state_dim(self) -> int:
        return int(self.base.state_dim)


class WithConstant(_WrappedFeatures):
    """``φ`` followed by the constant feature ``"1"``: lets θ learn a per-step survival bonus or step penalty.

    Without it, feature matching on tasks that end early (CartPole, Acrobot) can settle on a reward
    whose sign makes ending the episode optimal (docs/irl.md).
    """

    @property
    def names(self) -> tuple[str, ...]:
        return (*tuple(self.base.names), "1")

    @property
    def id(self) -> str:
        return f"{self.base.id}+1"

    def __call__(self, states: np.ndarray) -> np.ndarray:
        phi = np.asarray(self.base(states), dtype=np.float64)
        return np.concatenate([phi, np.ones((phi.shape[0], 1))], axis=1)


class ScaledFeatures(_WrappedFeatures):
    """``φ_i / σ_i``: features in units of their spread ``σ`` ``(k,)`` over the expert states.

    Raw polynomial features differ by orders of magnitude (Acrobot: ω₂² has σ ≈ 35, the constant 1);
    the raw θ step α·gap then moves θ almost only along the largest feature and the constant
    feature's step-penalty role is lost. Same names as the wrapped set: θ learned on these features
    maps back to the original units as θ_i / σ_i.
    """

    def __init__(self, features: FeatureFunction, scale: np.ndarray) -> None:
        scale = np.asarray(scale, dtype=np.float64)
        if scale.shape != (len(tuple(features.names)),) or not np.all(np.isfinite(scale)) or np.any(scale <= 0):
            raise RewardModelError(f"feature scales must be {len(tuple(features.names))} positive finite numbers, "
                                   f"got {scale.tolist()}")
        super().__init__(features)
        self.scale = scale

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.base.names)

    @property
    def id(self) -> str:
        return f"{self.base.id}/expert_std"

    def __call__(self, states: np.ndarray) -> np.ndarray:
        return np.asarray(self.base(states), dtype=np.float64) / self.scale


def expert_feature_scale(features: FeatureFunction, states: np.ndarray) -> np.ndarray:
    """``(k,)`` standard deviation of each feature over ``states`` ``(n, d)``; 1 where it is (near) zero."""
    spread = np.asarray(features(states), dtype=np.float64).std(axis=0)
    return np.where(spread > 1e-12, spread, 1.0)


def with_constant(features: FeatureFunction) -> FeatureFunction:
    """``features`` itself when it already has a ``"1"`` feature, else :class:`WithConstant` of it."""
    return features if "1" in tuple(features.names) else WithConstant(features)


def reward_scale(theta: FloatArray) -> float:
    """``1 / max(1, ‖θ‖)``: keeps the learner's reward bounded by ‖φ‖ however far θ grows.

    A large ‖θ‖ gives large value-function losses; SB3 clips the gradient norm of policy and value
    losses together, so without this the policy gradient is starved (docs/irl.md).
    """
    return 1.0 / max(1.0, float(np.linalg.norm(theta)))


def check_theta(theta: ArrayLike, k: int) -> FloatArray:
    """θ as a finite float64 ``(k,)`` copy, or :class:`RewardModelError`."""
    array = np.array(theta, dtype=np.float64, copy=True).reshape(-1)
    if array.shape != (k,):
        raise RewardModelError(f"theta has {array.size} weights for {k} features: pass one weight per feature")
    if not np.all(np.isfinite(array)):
        raise RewardModelError(f"theta {array.tolist()} is not finite: the IRL update diverged")
    return array


def check_features_fit(features: FeatureFunction, obs_dim: int) -> None:
    """Raise when the feature set was built for another state size than the env's observations."""
    if int(features.state_dim) != int(obs_dim):
        raise RewardModelError(
            f"feature set {features.id[:12]} expects states of size {features.state_dim} but the environment "
            f"observes {obs_dim} values: select features on demonstrations of this task"
        )


def learned_reward(features: FeatureFunction, theta: FloatArray, states: FloatArray, *,
                   normalize: bool = True) -> FloatArray:
    """``(N,)`` rewards ``scale · θᵀφ(s)`` for ``(N, d)`` states (scale = 1 unless ``normalize``)."""
    phi = np.asarray(features(np.asarray(states, dtype=np.float64)), dtype=np.float64)
    scale = reward_scale(theta) if normalize else 1.0
    return scale * (phi @ theta)


class LearnedRewardVecEnv(VecEnvWrapper):
    """Replaces the env reward by ``scale · θᵀφ(s')`` of the next observation, for the whole batch at once.

    ``s'`` of an env whose episode ended is its ``infos[i]["terminal_observation"]`` (SB3 has already
    reset that env and returns the reset observation in ``obs``).
    """

    def __init__(self, venv: VecEnv, features: FeatureFunction, theta: ArrayLike, *, normalize: bool = True) -> None:
        super().__init__(venv)
        shape = venv.observation_space.shape
        if shape is None or len(shape) != 1:
            raise RewardModelError(f"observation space {venv.observation_space} is not a flat vector: "
                                   "the learned reward needs 1-D observations")
        check_features_fit(features, shape[0])
        self.features = features
        self.normalize = normalize
        self.theta = check_theta(theta, len(features.names))
        self._true_returns = np.zeros(self.num_envs)
        self._learned_returns = np.zeros(self.num_envs)
        self._lengths: np.ndarray = np.zeros(self.num_envs, dtype=np.int64)

    @property
    def scale(self) -> float:
        """Factor the learner's reward is multiplied by (``RewardWeights.reward_scale``)."""
        return reward_scale(self.theta) if self.normalize else 1.0

    def set_theta(self, theta: ArrayLike) -> None:
        """Use new weights from the next step on (no env rebuild, no disk)."""
        self.theta = check_theta(theta, len(self.features.names))

    def reset(self) -> Any:
        self._true_returns[:] = 0.0
        self._learned_returns[:] = 0.0
        self._lengths[:] = 0
        return self.venv.reset()

    def step_wait(self) -> VecEnvStepReturn:
        obs, true_rewards, dones, infos = self.venv.step_wait()
        next_states = np.array(obs, dtype=np.float64, copy=True).reshape(self.num_envs, -1)
        for j in np.flatnonzero(dones):
            terminal = infos[j].get("terminal_observation")
            if terminal is not None:
                next_states[j] = np.asarray(terminal, dtype=np.float64).reshape(-1)
        rewards = learned_reward(self.features, self.theta, next_states, normalize=self.normalize)
        if not np.all(np.isfinite(rewards)):
            bad = int(np.flatnonzero(~np.isfinite(rewards))[0])
            raise RewardModelError(f"learned reward is not finite for state {next_states[bad].tolist()}: feature set "
                                   f"{self.features.id[:12]} returned non-finite values there")
        self._true_returns += true_rewards
        self._learned_returns += rewards
        self._lengths += 1
        new_infos: list[dict[str, Any]] = []
        for i, info in enumerate(infos):
            info = dict(info)
            info["true_reward"] = float(true_rewards[i])
            if dones[i]:
                info["true_episode_return"] = float(self._true_returns[i])
                info["learned_episode_return"] = float(self._learned_returns[i])
                info["episode_length"] = int(self._lengths[i])
                self._true_returns[i] = 0.0
                self._learned_returns[i] = 0.0
                self._lengths[i] = 0
            new_infos.append(info)
        return obs, rewards.astype(np.float32), dones, new_infos
