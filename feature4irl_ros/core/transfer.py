"""Transfer to changed conditions: policies evaluated as-is, fresh learners retrained on a reward.

The pieces of ``feature4irl transfer`` that need no bag and no process handling: a seeded random
policy (the normalisation's floor), a fresh learner trained for B env steps in a perturbed env on the
learned reward r(s', a) = c·θᵀφ(s', a) or on the true reward (the ceiling), the normalised score, and the
expert's relative drop. Every evaluation is on the held-out test seeds, with the TRUE reward of
the condition's env.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from feature4irl_ros.core.evaluation import (
    EvalResult,
    Policy,
    evaluate_policy,
    model_policy,
    train_seeds,
)
from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.core.learners import (
    LearnerConfig,
    build_learner,
    make_reward_venv,
    make_true_reward_venv,
    with_observation_normalization,
)
from feature4irl_ros.core.perturbation import Condition
from feature4irl_ros.core.reward_wrapper import FeatureFunction, reward_feature_variants
from feature4irl_ros.errors import InputError

# Seed-stream tags of a retrain (distinct from the IRL loop's 1..4); ours and the ceiling share them,
# so the two differ only in their reward.
_RETRAIN_MODEL, _RETRAIN_ENV = 101, 102
EXPERT_DROP = 0.2  # a condition "hurts the expert" when its return falls by this fraction of |nominal|
CEILING_FRACTION = 0.9  # issue 14's target where the expert is hurt: ours >= this x the ceiling (normalised)


@dataclass(frozen=True)
class LearnedReward:
    """r(s', a) = ``scale`` · θᵀφ(s', a): φ = ``features``, then ``a_j²`` for ``action_dim`` action entries
    (0: none), then the constant "1" (when θ has one more weight)."""

    features: FeatureSet
    theta: tuple[float, ...]
    scale: float = 1.0
    action_dim: int = 0
    action_names: tuple[str, ...] = ()  # the joint each action entry drives (names the a_j² features)

    def feature_function(self) -> FeatureFunction:
        variants = reward_feature_variants(self.features, [self.action_dim], self.action_names)
        for variant in variants:
            if len(variant.names) == len(self.theta):
                return variant
        raise InputError(f"reward has {len(self.theta)} weights for {len(variants[-1].names)} features "
                         "(+1 for the constant): store θ with the feature set it was learned on")

    def weights(self) -> NDArray[np.float64]:
        """``(k,)`` θ times the scale: the reward with no further normalisation."""
        return float(self.scale) * np.asarray(self.theta, dtype=np.float64)

    def to_dict(self) -> dict[str, Any]:
        data = {"features": self.features.to_dict(), "theta": list(self.theta), "scale": self.scale}
        if self.action_names:
            data["action_names"] = list(self.action_names)
        return {**data, "action_dim": self.action_dim} if self.action_dim else data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> LearnedReward:
        return cls(FeatureSet.from_dict(data["features"]), tuple(float(t) for t in data["theta"]),
                   float(data.get("scale", 1.0)), int(data.get("action_dim", 0)),
                   tuple(str(n) for n in data.get("action_names", ())))


def evaluation_record(result: EvalResult, *, wall_s: float, **extra: Any) -> dict[str, Any]:
    """One condition's entry in a cell: mean, std, the 10 returns and their test seeds."""
    return {"return_mean": result.mean, "return_std": result.std, "returns": result.returns.tolist(),
            "test_seeds": list(result.seeds), "wall_s": wall_s, **extra}


def evaluate_in(policy: Policy, env_id: str, condition: Condition) -> dict[str, Any]:
    """``policy`` as-is in ``condition`` on the test seeds (true reward)."""
    start = time.perf_counter()
    result, _ = evaluate_policy(policy, env_id, condition=condition)
    return evaluation_record(result, wall_s=time.perf_counter() - start, env_steps=0)


def retrain(env_id: str, learner: LearnerConfig, *, steps: int, seed: int, condition: Condition,
            reward: LearnedReward | None, progress_label: str | None = None,
            progress_every_s: float = 60.0) -> dict[str, Any]:
    """A fresh learner trained ``steps`` env steps in ``condition`` on ``reward`` (None: the true reward,
    the ceiling), then evaluated deterministically with the true reward on the test seeds.

    ``progress_label``: print ``[label] steps/total, ...`` on stderr every ``progress_every_s`` seconds
    (a MuJoCo cell trains for many minutes)."""
    import torch

    from feature4irl_ros.core.sb3_settings import ProgressLine

    if steps < 1:
        raise InputError(f"retrain budget must be >= 1 env step, got {steps}")
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    start = time.perf_counter()
    if reward is None:
        venv: Any = make_true_reward_venv(env_id, n_envs=learner.n_envs, condition=condition)
    else:
        venv = make_reward_venv(env_id, reward.feature_function(), reward.weights(), n_envs=learner.n_envs,
                                normalize_reward=False, condition=condition)
    venv.seed(train_seeds(seed, _RETRAIN_ENV)[0])
    venv = with_observation_normalization(learner, venv)
    model = build_learner(learner, venv, seed=train_seeds(seed, _RETRAIN_MODEL)[0])
    callback = None if progress_label is None else ProgressLine(progress_label, steps, every_s=progress_every_s)
    model.learn(total_timesteps=int(steps), progress_bar=False, callback=callback)
    train_s = time.perf_counter() - start
    policy = model_policy(model, deterministic=True)
    venv.close()
    result, _ = evaluate_policy(policy, env_id, condition=condition)
    return evaluation_record(result, wall_s=time.perf_counter() - start, train_s=train_s,
                             env_steps=int(model.num_timesteps), retrain_steps=int(steps))


def expert_drop(nominal: float, value: float) -> float:
    """Fraction of ``|nominal|`` the expert's return lost in a condition (negative: it did better)."""
    return float((nominal - value) / max(abs(nominal), 1e-9))


def conditions_of(entries: Sequence[Mapping[str, Any]]) -> list[Condition]:
    """The nominal condition followed by ``entries`` (``{"perturb": {...}, "reset_noise": x}``), duplicates dropped."""
    conditions = [Condition()]
    for entry in entries:
        condition = Condition.from_dict(entry)
        if condition.name not in {c.name for c in conditions}:
            conditions.append(condition)
    return conditions
