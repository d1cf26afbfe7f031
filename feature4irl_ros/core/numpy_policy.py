"""A numpy forward pass of SB3 MLP policies, for acting one observation at a time.

A hand-written fast path beside SB3's ``model.predict``, measured by ``benchmarks/bench_policy.py`` in the
same run (figures in docs/graph.md); tests compare its actions with ``predict``.
Supported: PPO/A2C ``ActorCriticPolicy`` with a flatten extractor and Discrete or Box (diagonal Gaussian,
no gSDE) actions, and SAC actors (squashed Gaussian, no gSDE); MLP layers of Linear + Tanh/ReLU/Identity.
Anything else returns None from :func:`compile_actor` and the caller keeps ``ExpertPolicy.act``.

Stochastic actions draw from a ``numpy.random.Generator`` seeded by the caller, so the stream of
actions is reproducible, but not the same numbers SB3's torch sampling would give.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

F32 = np.float32
_LOG_STD_MIN, _LOG_STD_MAX = -20.0, 2.0  # SAC actor's clamp (stable_baselines3.sac.policies)

Layer = tuple[NDArray[np.float32], NDArray[np.float32], Callable[[NDArray[np.float32]], NDArray[np.float32]]]


def _identity(x: NDArray[np.float32]) -> NDArray[np.float32]:
    return x


def _relu(x: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.maximum(x, F32(0.0))


def _tanh(x: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.tanh(x)


def _linear(module: Any) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    weight = module.weight.detach().cpu().numpy().astype(F32).T.copy()  # (in, out): x @ W
    bias = (module.bias.detach().cpu().numpy().astype(F32) if module.bias is not None
            else np.zeros(weight.shape[1], dtype=F32))
    return weight, bias


def _mlp(sequential: Any) -> list[Layer] | None:
    """``nn.Sequential`` of Linear/Tanh/ReLU/Identity as (W, b, activation) layers; None if anything else."""
    from torch import nn

    layers: list[Layer] = []
    for module in sequential:
        if isinstance(module, nn.Linear):
            weight, bias = _linear(module)
            layers.append((weight, bias, _identity))
        elif isinstance(module, (nn.Tanh, nn.ReLU)) and layers and layers[-1][2] is _identity:
            weight, bias, _ = layers[-1]
            layers[-1] = (weight, bias, _tanh if isinstance(module, nn.Tanh) else _relu)
        elif isinstance(module, nn.Identity):
            continue
        else:
            return None
    return layers


def _forward(layers: Sequence[Layer], x: NDArray[np.float32]) -> NDArray[np.float32]:
    for weight, bias, activation in layers:
        x = activation(x @ weight + bias)
    return x


@dataclass
class FastActor:
    """``act(obs)``: ``(N, d)`` raw float64 observations -> ``(N,)`` int64 (Discrete) or ``(N, m)`` float32 (Box).

    ``kind`` is "categorical", "gaussian" (PPO Box, clipped to the bounds) or "squashed" (SAC, tanh
    then rescaled to the bounds). Observation normalisation (frozen running mean/var) is applied first.
    """

    kind: str
    latent: list[Layer]
    head: tuple[NDArray[np.float32], NDArray[np.float32]]
    log_std: NDArray[np.float32] | tuple[NDArray[np.float32], NDArray[np.float32]] | None
    low: NDArray[np.float32] | None
    high: NDArray[np.float32] | None
    deterministic: bool
    rng: np.random.Generator
    obs_mean: NDArray[np.float64] | None = None
    obs_scale: NDArray[np.float64] | None = None
    clip_obs: float = 10.0

    def act(self, obs: NDArray[np.float64]) -> NDArray[Any]:
        x = np.asarray(obs, dtype=np.float64)
        if self.obs_mean is not None and self.obs_scale is not None:
            x = np.clip((x - self.obs_mean) / self.obs_scale, -self.clip_obs, self.clip_obs)
        latent = _forward(self.latent, x.astype(F32))
        out = latent @ self.head[0] + self.head[1]
        if self.kind == "categorical":
            if self.deterministic:
                return np.argmax(out, axis=1).astype(np.int64)
            logits = out.astype(np.float64)
            probs = np.exp(logits - logits.max(axis=1, keepdims=True))
            cdf = np.cumsum(probs, axis=1)
            draws = self.rng.random((len(out), 1)) * cdf[:, -1:]
            return np.minimum((cdf < draws).sum(axis=1), out.shape[1] - 1).astype(np.int64)
        assert self.low is not None and self.high is not None
        if self.kind == "gaussian":
            action = out
            if not self.deterministic:
                assert isinstance(self.log_std, np.ndarray)
                action = out + np.exp(self.log_std) * self.rng.standard_normal(out.shape).astype(F32)
            return np.clip(action, self.low, self.high)
        mean = out
        if not self.deterministic:
            assert isinstance(self.log_std, tuple)
            log_std = np.clip(latent @ self.log_std[0] + self.log_std[1], _LOG_STD_MIN, _LOG_STD_MAX)
            mean = out + np.exp(log_std) * self.rng.standard_normal(out.shape).astype(F32)
        squashed = np.tanh(mean)
        return self.low + F32(0.5) * (squashed + F32(1.0)) * (self.high - self.low)


def compile_actor(expert: Any, *, deterministic: bool, seed: int) -> FastActor | None:
    """A :class:`FastActor` with the weights of ``expert`` (an ``ExpertPolicy``), or None when unsupported."""
    from stable_baselines3.common.distributions import CategoricalDistribution, DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.torch_layers import FlattenExtractor
    from stable_baselines3.sac.policies import SACPolicy

    policy = expert.model.policy
    action_space = expert.action_space
    if not isinstance(expert.observation_space, gym.spaces.Box) or len(expert.observation_space.shape) != 1:
        return None
    rng = np.random.default_rng(seed)
    common: dict[str, Any] = {"deterministic": deterministic, "rng": rng}
    if expert.obs_rms is not None:
        common.update(obs_mean=np.asarray(expert.obs_rms.mean, dtype=np.float64),
                      obs_scale=np.sqrt(np.asarray(expert.obs_rms.var, dtype=np.float64) + expert.epsilon),
                      clip_obs=float(expert.clip_obs))
    box = isinstance(action_space, gym.spaces.Box)
    bounds: dict[str, Any] = {"low": None, "high": None}
    if box:
        bounds = {"low": action_space.low.astype(F32), "high": action_space.high.astype(F32)}
    if isinstance(policy, ActorCriticPolicy):
        if not isinstance(policy.pi_features_extractor, FlattenExtractor) or policy.use_sde or policy.squash_output:
            return None
        latent = _mlp(policy.mlp_extractor.policy_net)
        if latent is None:
            return None
        if isinstance(policy.action_dist, CategoricalDistribution) and isinstance(action_space, gym.spaces.Discrete):
            if int(action_space.start) != 0:
                return None
            return FastActor("categorical", latent, _linear(policy.action_net), None, **bounds, **common)
        if isinstance(policy.action_dist, DiagGaussianDistribution) and box:
            log_std = policy.log_std.detach().cpu().numpy().astype(F32)
            return FastActor("gaussian", latent, _linear(policy.action_net), log_std, **bounds, **common)
        return None
    if isinstance(policy, SACPolicy) and box:
        actor = policy.actor
        if not isinstance(actor.features_extractor, FlattenExtractor) or actor.use_sde:
            return None
        latent = _mlp(actor.latent_pi)
        if latent is None:
            return None
        return FastActor("squashed", latent, _linear(actor.mu), _linear(actor.log_std), **bounds, **common)
    return None
