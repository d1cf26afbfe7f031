"""MaxEnt IRL (Algorithm 1 of the seed paper): θ of r(s) = θᵀφ(s) by feature-expectation matching.

Each epoch: train the policy on the current reward (PPO/SAC, in memory), collect N rollouts, compute
μ_a, the gap μ_e − μ_a and step θ uphill on the log-likelihood; decay the step size; checkpoint.
"""

from __future__ import annotations

import copy
import dataclasses
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from numpy.typing import NDArray
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from feature4irl_ros.core.checkpoint import RunDirectory, restore_rng_state
from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.core.episode_recorder import EpisodeRecorder
from feature4irl_ros.core.evaluation import (
    EvalResult,
    check_disjoint_from_eval,
    collect_episodes,
    evaluate_policy,
    feature_expectations,
    model_policy,
    train_seeds,
    wasserstein_2d,
)
from feature4irl_ros.core.joint_state import actuated_joints
from feature4irl_ros.core.learners import (
    LearnerConfig,
    build_learner,
    check_algo_fits,
    load_learner,
    make_reward_venv,
    with_observation_normalization,
)
from feature4irl_ros.core.obs_stats import restore, snapshot
from feature4irl_ros.core.reward_wrapper import (
    FeatureFunction,
    ScaledFeatures,
    WithActionSquares,
    action_dim_of,
    check_features_fit,
    evaluate_features,
    expert_feature_scale,
    names_for_actions,
    reward_scale,
    with_constant,
)
from feature4irl_ros.core.tasks import make_env, task_settings
from feature4irl_ros.errors import InputError

FloatArray = NDArray[np.float64]
STEP_RULES = ("raw", "relative")
FEATURE_SCALINGS = ("none", "expert_std")
THETA_INITS = ("uniform", "zero")
ACTION_FEATURES = ("", "squares")
MU_LEARNER_SOURCES = ("rollouts", "training")
RETURNED_REWARDS = ("best_gap", "epoch_mean")
# Tags of the seed streams derived from the run seed (one stream per use, so they never coincide).
_THETA, _MODEL, _TRAIN_ENV, _ROLLOUT = 1, 2, 3, 4


class IrlDivergenceError(InputError):
    """θ or the gap became non-finite; the last good checkpoint is kept."""


@dataclass(frozen=True)
class IrlConfig:
    """Settings of the outer loop (Table I: ``learning_rate`` 0.2, ``learning_decay`` 0.97).

    ``step_rule``: ``"raw"`` θ += α·gap (the authors' code); ``"relative"`` θ += α·gap / ‖μ_e‖, a step
    that does not grow with episode length or feature units. ``feature_gamma``: discount of the
    feature expectations (None = plain sums, as in the paper). ``eval_episodes``: test episodes with
    the true reward after every epoch (0 = none). ``add_constant``: append the constant feature "1"
    (see :class:`~feature4irl_ros.core.reward_wrapper.WithConstant`) unless the set already has it.
    ``stop_rel_gap``: stop once ‖μ_e − μ_a‖ / ‖μ_e‖ stayed below it for ``stop_patience`` epochs in a
    row (feature matching reached; uses no true reward). ``max_wall_s``: no epoch that would end
    after this many seconds (judged by the previous epoch's duration).
    ``feature_scaling``: ``"none"`` (raw features, as in the paper) or ``"expert_std"`` (each feature
    divided by its standard deviation over the expert states before the loop, see
    :class:`~feature4irl_ros.core.reward_wrapper.ScaledFeatures`); reported θ is always in the units of
    the given features. ``final_policy``: ``"best_gap"`` returns the policy (and the θ it was trained
    on) of the epoch whose rollouts matched μ_e best, smallest ‖gap‖ — warm-started learners can
    drift away from a matched policy in later epochs (docs/irl.md); ``"last"`` returns the
    last epoch's. ``theta_init``: ``"uniform"`` θ ~ U[-1, 1] from the run seed (the paper) or
    ``"zero"`` (the first epoch trains on a zero reward, so its rollouts are those of an untrained
    policy and the first step points from them towards the expert). ``action_features``: ``""``
    (a reward of the state only, as in the paper) or ``"squares"`` (append ``a_j²`` per action entry,
    :class:`~feature4irl_ros.core.reward_wrapper.WithActionSquares`: a learned control cost; continuous
    actions only). ``mu_learner_from``: ``"rollouts"`` (``num_rollouts`` extra episodes of the trained
    policy estimate μ_learner, counted in ``env_steps``) or ``"training"`` (the episodes the learner
    finished while training this epoch, :class:`~feature4irl_ros.core.episode_recorder.EpisodeRecorder`,
    as GAIL reuses its generator's samples; an epoch in which none finished falls back to rollouts).
    ``returned_reward``: the reward :class:`IrlResult` hands on for retraining elsewhere: ``"best_gap"``
    (the one the returned policy trained on) or ``"epoch_mean"`` (the mean of the rewards every epoch
    trained on, an averaged iterate; :func:`returned_reward`). It changes no epoch of the loop.
    """

    epochs: int = 100
    learning_rate: float = 0.2
    learning_decay: float = 0.97
    num_rollouts: int = 20
    step_rule: str = "raw"
    feature_gamma: float | None = None
    normalize_reward: bool = True
    rollout_deterministic: bool = False
    eval_episodes: int = 10
    wasserstein_points: int = 1000
    add_constant: bool = True
    stop_rel_gap: float | None = None
    stop_patience: int = 3
    max_wall_s: float | None = None
    final_policy: str = "best_gap"
    feature_scaling: str = "none"
    theta_init: str = "uniform"
    action_features: str = ""
    mu_learner_from: str = "rollouts"
    returned_reward: str = "best_gap"

    def __post_init__(self) -> None:
        if self.returned_reward not in RETURNED_REWARDS:
            raise InputError(f"unknown returned_reward '{self.returned_reward}': choose one of "
                             f"{', '.join(RETURNED_REWARDS)}")
        if self.mu_learner_from not in MU_LEARNER_SOURCES:
            raise InputError(f"unknown mu_learner_from '{self.mu_learner_from}': choose one of "
                             f"{', '.join(MU_LEARNER_SOURCES)}")
        if self.action_features not in ACTION_FEATURES:
            raise InputError(f"unknown action_features '{self.action_features}': choose '' (none) or 'squares'")
        if self.theta_init not in THETA_INITS:
            raise InputError(f"unknown theta_init '{self.theta_init}': choose one of {', '.join(THETA_INITS)}")
        if self.feature_scaling not in FEATURE_SCALINGS:
            raise InputError(f"unknown feature_scaling '{self.feature_scaling}': choose one of "
                             f"{', '.join(FEATURE_SCALINGS)}")
        if self.step_rule not in STEP_RULES:
            raise InputError(f"unknown step_rule '{self.step_rule}': choose one of {', '.join(STEP_RULES)}")
        if self.epochs < 1 or self.num_rollouts < 1:
            raise InputError(f"epochs ({self.epochs}) and num_rollouts ({self.num_rollouts}) must be >= 1")
        if self.final_policy not in ("best_gap", "last"):
            raise InputError(f"unknown final_policy '{self.final_policy}': choose best_gap or last")
        if not (self.learning_rate > 0 and 0 < self.learning_decay <= 1):
            raise InputError(f"need learning_rate > 0 and 0 < learning_decay <= 1, got {self.learning_rate}, "
                             f"{self.learning_decay}")

    @classmethod
    def from_task(cls, env_id: str, **overrides: Any) -> IrlConfig:
        """Table I values (``epochs``, ``learning_rate``, ``learning_decay``) and the task's
        ``feature_scaling``, ``feature_gamma``, ``theta_init``, ``action_features`` and ``returned_reward``
        of ``env_id``, plus overrides."""
        irl = task_settings(env_id)["irl"]
        values = {key: irl[key] for key in ("epochs", "learning_rate", "learning_decay", "feature_scaling",
                                            "feature_gamma", "theta_init", "action_features", "returned_reward")
                  if key in irl}
        values.update(overrides)
        return cls(**values)


@dataclass(frozen=True)
class EpochStats:
    """What one epoch produced (``theta`` = weights after the update; returns in true-reward units)."""

    epoch: int
    feature_names: tuple[str, ...]
    theta: tuple[float, ...]
    theta_before: tuple[float, ...]
    gap: tuple[float, ...]
    gap_norm: float
    learning_rate: float
    reward_scale: float
    true_return_mean: float
    true_return_std: float
    learned_return_mean: float
    eval_return_mean: float
    eval_return_std: float
    wasserstein: float
    env_steps: int
    train_s: float
    wall_s: float

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EpochStats:
        tuples = ("feature_names", "theta", "theta_before", "gap")
        values: dict[str, Any] = {k: tuple(v) if k in tuples else v for k, v in data.items()}
        return cls(**values)


def returned_reward(history: list[EpochStats], best_epoch: int, rule: str) -> tuple[tuple[float, ...], float]:
    """``(θ, scale)`` of the reward a run hands on (``IrlConfig.returned_reward``), in the given features' units.

    ``best_gap``: θ before epoch ``best_epoch``'s update and its scale, the reward the returned policy trained
    on. ``epoch_mean``: the mean over every epoch of scale_k · θ_k (θ before epoch k's update), scale 1: the
    mean of the rewards the epochs trained on, itself a linear reward over the same features.
    """
    if rule not in RETURNED_REWARDS:
        raise InputError(f"unknown returned_reward '{rule}': choose one of {', '.join(RETURNED_REWARDS)}")
    if not history:
        raise InputError("the run has no finished epoch, so it has no reward to return")
    if rule == "epoch_mean":
        mean = np.mean([h.reward_scale * np.asarray(h.theta_before) for h in history], axis=0)
        return tuple(float(w) for w in mean), 1.0
    best = next((h for h in history if h.epoch == best_epoch), None)
    if best is None:
        raise InputError(f"epoch {best_epoch} is not in the run's history (epochs "
                         f"{history[0].epoch}-{history[-1].epoch})")
    return best.theta_before, best.reward_scale


@dataclass
class IrlResult:
    """Final θ (after the last update), the policy (of ``best_epoch``, see ``IrlConfig.final_policy``),
    per-epoch history; ``stopped`` when the stop flag ended the run early, ``converged`` by ``stop_rel_gap``.
    ``reward_theta`` and ``reward_scale``: the reward it hands on (``IrlConfig.returned_reward``).
    """

    theta: FloatArray
    model: BaseAlgorithm
    history: list[EpochStats]
    expert_feature_expectations: FloatArray
    stopped: bool = False
    converged: bool = False
    best_epoch: int = 0
    wall_s: float = 0.0
    final_eval: EvalResult | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    reward_theta: tuple[float, ...] = ()
    reward_scale: float = 1.0


class _StopCallback(BaseCallback):
    def __init__(self, stop: threading.Event) -> None:
        super().__init__()
        self.stop = stop

    def _on_step(self) -> bool:
        return not self.stop.is_set()


def _check_finite(name: str, values: FloatArray, epoch: int, run_dir: Path | None) -> None:
    if not np.all(np.isfinite(values)):
        kept = f"; the last good checkpoint in {run_dir} is kept" if run_dir else ""
        raise IrlDivergenceError(f"{name} became non-finite at epoch {epoch}: {values.tolist()}{kept}. "
                                 "Lower learning_rate, use step_rule='relative' or check the features")


def ascent_step(theta: FloatArray, gap: FloatArray, alpha: float, *, rule: str, mu_expert: FloatArray) -> FloatArray:
    """θ + α·gap (``raw``) or θ + α·gap/‖μ_e‖ (``relative``).

    The paper writes θ ← θ − α∇L with ∇L = μ_e − μ_a; that would descend the log-likelihood
    Σ log P(τ|θ) = Σ θᵀφ(τ) − log Z, whose gradient is +(μ_e − μ_a). We go uphill, as the authors'
    code does (it adds α(μ_e − μ_a)): weights of features the expert sees more of go up.
    """
    if rule == "relative":
        return theta + alpha * gap / max(float(np.linalg.norm(mu_expert)), 1e-12)
    return theta + alpha * gap


class MaxEntIRL:
    """One IRL run: ``MaxEntIRL(env_id, features, demos, seed=...).run()``.

    ``self.features`` is the reward's feature function (the given one, scaled when
    ``irl.feature_scaling`` says so, plus "1" when ``add_constant``); θ has one weight per
    ``self.features.names``. Reported θ (:class:`EpochStats`, :class:`IrlResult`) is in the units of
    the given features, so ``reward_scale · θᵀφ(s)`` with the unscaled φ is the learner's reward.

    ``on_epoch(stats)`` is called after every completed (and checkpointed) epoch, ``on_phase(phase,
    epoch)`` at each phase change ("training", "rollouts", "update"). Setting ``stop`` ends the run
    at the next environment step or phase boundary; the unfinished epoch is discarded.
    """

    def __init__(self, env_id: str, features: FeatureFunction, demos: Demonstrations, *, seed: int,
                 irl: IrlConfig | None = None, learner: LearnerConfig | None = None,
                 run_dir: Path | str | None = None,
                 on_epoch: Callable[[EpochStats], None] | None = None,
                 on_phase: Callable[[str, int], None] | None = None,
                 stop: threading.Event | None = None) -> None:
        self.env_id = env_id
        self.irl = irl or IrlConfig.from_task(env_id)
        self.demos = demos
        self.seed = int(seed)
        self.learner = learner or LearnerConfig.from_task(env_id)
        self.run_dir = RunDirectory(run_dir) if run_dir is not None else None
        self.on_epoch = on_epoch
        self.on_phase = on_phase
        self.stop = stop or threading.Event()
        env = make_env(env_id)
        try:
            obs_shape = env.observation_space.shape
            action_space = env.action_space
            check_algo_fits(self.learner, action_space)
            action_names = actuated_joints(env)  # names the a_j² features by joint where the model tells
        finally:
            env.close()
        check_features_fit(features, int(obs_shape[0]) if obs_shape else -1)
        if demos.state_dim != features.state_dim:
            raise InputError(f"demonstrations have states of size {demos.state_dim}, the feature set "
                             f"{features.state_dim}: select features on these demonstrations")
        check_disjoint_from_eval(demos)
        if self.irl.action_features and not action_dim_of(features):
            if not isinstance(action_space, gym.spaces.Box):
                raise InputError(f"action_features '{self.irl.action_features}' needs continuous actions, but "
                                 f"{env_id} has {action_space}: leave action_features empty for this task")
            action_dim = int(np.prod(action_space.shape))
            features = WithActionSquares(features, action_dim, names_for_actions(action_names, action_dim))
        base = features
        if self.irl.feature_scaling == "expert_std":
            expert_actions = demos.actions_per_state() if action_dim_of(features) else None
            base = ScaledFeatures(features, expert_feature_scale(features, demos.states, expert_actions))
        self.features: FeatureFunction = with_constant(base) if self.irl.add_constant else base
        # θ_internal / unit_scale = θ in the given features' units (the constant keeps scale 1)
        scale = base.scale if isinstance(base, ScaledFeatures) else np.ones(len(tuple(base.names)))
        self.unit_scale = np.concatenate([scale, np.ones(len(tuple(self.features.names)) - len(scale))])

    def in_feature_units(self, theta: FloatArray) -> FloatArray:
        """θ of the (possibly scaled) loop features → weights of the given features (+ "1")."""
        return np.asarray(theta, dtype=np.float64) / self.unit_scale

    def run_spec(self) -> dict[str, Any]:
        """What identifies this run (checked on resume)."""
        return {"env_id": self.env_id, "seed": self.seed, "feature_set_id": self.features.id,
                "feature_names": list(self.features.names),
                # epochs is left out so a finished run can be extended by resuming it with more epochs,
                # returned_reward since it changes no epoch (only what is handed on at the end)
                "irl": {k: v for k, v in dataclasses.asdict(self.irl).items()
                        if k not in ("epochs", "returned_reward")},
                "learner": self.learner.to_dict(), "demo_episodes": len(self.demos),
                "demo_states": self.demos.total_states}

    @staticmethod
    def run_spec_defaults() -> dict[str, Any]:
        """Default values of the settings in ``run_spec`` (a checkpoint that predates one ran with it)."""
        return {"irl": dataclasses.asdict(IrlConfig()), "learner": LearnerConfig().to_dict()}

    def initial_theta(self) -> FloatArray:
        """θ ~ U[-1, 1]^k from the run seed, or zeros (``IrlConfig.theta_init``); shape (k,)."""
        if self.irl.theta_init == "zero":
            return np.zeros(len(self.features.names))
        rng = np.random.default_rng(train_seeds(self.seed, _THETA)[0])
        return rng.uniform(-1.0, 1.0, size=len(self.features.names))

    def _phase(self, phase: str, epoch: int) -> None:
        if self.on_phase is not None:
            self.on_phase(phase, epoch)

    def run(self, *, resume: bool = False) -> IrlResult:
        """Run (or resume from the last complete checkpoint) until ``irl.epochs`` or ``stop``."""
        torch.set_num_threads(1)
        torch.use_deterministic_algorithms(True)
        start = time.perf_counter()
        cfg, lcfg = self.irl, self.learner
        mu_e = feature_expectations(self.features, self.demos, gamma=cfg.feature_gamma)
        _check_finite("expert feature expectation", mu_e, 0, None)
        expert_states = self.demos.states
        theta = self.initial_theta()
        history: list[EpochStats] = []
        venv = make_reward_venv(self.env_id, self.features, theta, n_envs=lcfg.n_envs,
                                normalize_reward=cfg.normalize_reward)
        recorder = EpisodeRecorder(venv) if cfg.mu_learner_from == "training" else None
        learner_env = with_observation_normalization(lcfg, venv if recorder is None else recorder)
        model: BaseAlgorithm | None = None
        first_epoch, env_steps, wall_offset = 1, 0, 0.0
        if self.run_dir is not None:
            self.run_dir.init(self.run_spec(), resume=resume, defaults=self.run_spec_defaults())
            if resume and self.run_dir.latest_epoch() is not None:
                ckpt = self.run_dir.load()
                theta = np.array(ckpt.state["theta"], dtype=np.float64)
                history = [EpochStats.from_dict(h) for h in ckpt.state["history"]]
                env_steps = int(ckpt.state["env_steps"])
                wall_offset = float(ckpt.state["wall_s"])
                first_epoch = ckpt.epoch + 1
                venv.set_theta(theta)
                model = load_learner(lcfg, str(ckpt.policy_path), learner_env)
                if ckpt.replay_buffer_path is not None and isinstance(model, OffPolicyAlgorithm):
                    model.load_replay_buffer(ckpt.replay_buffer_path)
                restore_rng_state(ckpt.rng, model)
        stopped = converged = False
        best: tuple[float, int, dict[str, Any], Any] | None = None  # gap, epoch, weights, obs statistics
        for epoch in range(first_epoch, cfg.epochs + 1):
            if self.stop.is_set():
                stopped = True
                break
            if cfg.max_wall_s is not None and history:
                # do not start an epoch expected (from the last one's duration) to end past the budget
                last_s = history[-1].wall_s - (history[-2].wall_s if len(history) > 1 else 0.0)
                if history[-1].wall_s + last_s > cfg.max_wall_s:
                    break
            if cfg.stop_rel_gap is not None and _converged(history, cfg, float(np.linalg.norm(mu_e))):
                converged = True
                break
            alpha = cfg.learning_rate * cfg.learning_decay ** (epoch - 1)
            theta_before = theta.copy()
            venv.set_theta(theta)
            venv.seed(train_seeds(self.seed, _TRAIN_ENV, epoch)[0])
            self._phase("training", epoch)
            t0 = time.perf_counter()
            if model is None or lcfg.retrain == "fresh":
                model = build_learner(lcfg, learner_env, seed=train_seeds(self.seed, _MODEL, epoch)[0])
            else:
                model._last_obs = None  # reset envs from this epoch's seeds (same after a resume)
                if isinstance(model, OffPolicyAlgorithm):
                    _relabel_replay_buffer(model, self.features, theta, normalize=cfg.normalize_reward)
            steps_before = model.num_timesteps
            if recorder is not None:
                recorder.start()
            model.learn(total_timesteps=lcfg.timesteps_per_epoch, reset_num_timesteps=lcfg.retrain == "fresh",
                        callback=_StopCallback(self.stop), progress_bar=False)
            if self.stop.is_set():
                stopped = True
                break
            train_s = time.perf_counter() - t0
            env_steps += model.num_timesteps - steps_before
            self._phase("rollouts", epoch)
            rollouts = None if recorder is None else recorder.take(env_id=self.env_id)
            if rollouts is None:
                seeds = train_seeds(self.seed, _ROLLOUT, epoch, n=cfg.num_rollouts)
                rollouts = collect_episodes(model_policy(model, deterministic=cfg.rollout_deterministic),
                                            self.env_id, seeds, n_parallel=lcfg.n_envs)
                env_steps += int(rollouts.lengths.sum() - len(rollouts))
            self._phase("update", epoch)
            mu_a = feature_expectations(self.features, rollouts, gamma=cfg.feature_gamma)
            gap = mu_e - mu_a
            _check_finite("feature-expectation gap", gap, epoch, self.run_dir.path if self.run_dir else None)
            theta = ascent_step(theta, gap, alpha, rule=cfg.step_rule, mu_expert=mu_e)
            _check_finite("theta", theta, epoch, self.run_dir.path if self.run_dir else None)
            learned = [float(np.sum(_learned(self.features, theta_before, ep.states[1:], cfg.normalize_reward,
                                             actions=ep.actions)))
                       for ep in rollouts]
            eval_mean = eval_std = float("nan")
            if cfg.eval_episodes > 0:
                result, _ = evaluate_policy(model_policy(model, deterministic=True), self.env_id,
                                            n_episodes=cfg.eval_episodes)
                eval_mean, eval_std = result.mean, result.std
            distance = wasserstein_2d(expert_states, rollouts.states, max_points=cfg.wasserstein_points,
                                      seed=train_seeds(self.seed, _ROLLOUT, epoch, 0)[0])
            returns = rollouts.true_returns()
            stats = EpochStats(
                epoch=epoch, feature_names=tuple(self.features.names),
                theta=tuple(self.in_feature_units(theta).tolist()),
                theta_before=tuple(self.in_feature_units(theta_before).tolist()),
                gap=tuple(gap.tolist()), gap_norm=float(np.linalg.norm(gap)), learning_rate=alpha,
                reward_scale=reward_scale(theta_before) if cfg.normalize_reward else 1.0,
                true_return_mean=float(returns.mean()), true_return_std=float(returns.std()),
                learned_return_mean=float(np.mean(learned)), eval_return_mean=eval_mean, eval_return_std=eval_std,
                wasserstein=distance, env_steps=env_steps, train_s=train_s,
                wall_s=wall_offset + time.perf_counter() - start)
            history.append(stats)
            if cfg.final_policy == "best_gap" and (best is None or stats.gap_norm < best[0]):
                best = (stats.gap_norm, epoch, copy.deepcopy(model.policy.state_dict()), snapshot(learner_env))
            if self.run_dir is not None:
                state = {"epoch": epoch, "theta": theta.tolist(), "env_steps": env_steps, "wall_s": stats.wall_s,
                         "mu_expert": mu_e.tolist(), "mu_learner": mu_a.tolist(),
                         "history": [h.to_dict() for h in history]}
                self.run_dir.save(epoch, state, model, save_replay_buffer=lcfg.retrain == "warm")
            if self.on_epoch is not None:
                self.on_epoch(stats)
        if model is None:
            raise InputError("the run stopped before its first epoch finished: nothing was trained")
        best_epoch = len(history) and history[-1].epoch
        if cfg.final_policy == "best_gap" and history:
            # after a resume the earlier epochs' policies are on disk, not in memory
            best_epoch = min(history, key=lambda h: h.gap_norm).epoch
            if best is not None and best[1] == best_epoch:
                model.policy.load_state_dict(best[2])
                restore(learner_env, best[3])
            elif self.run_dir is not None and best_epoch != history[-1].epoch:
                model = load_learner(lcfg, str(self.run_dir.load(best_epoch).policy_path), learner_env)
        reward_theta, scale = returned_reward(history, best_epoch, cfg.returned_reward) if history else ((), 1.0)
        return IrlResult(theta=self.in_feature_units(theta), best_epoch=best_epoch, model=model, history=history,
                         expert_feature_expectations=mu_e, reward_theta=reward_theta, reward_scale=scale,
                         stopped=stopped, converged=converged, wall_s=wall_offset + time.perf_counter() - start)


def _converged(history: list[EpochStats], cfg: IrlConfig, mu_norm: float) -> bool:
    recent = history[-cfg.stop_patience:]
    limit = float(cfg.stop_rel_gap or 0.0) * max(mu_norm, 1e-12)
    return len(recent) == cfg.stop_patience and all(h.gap_norm < limit for h in recent)


def _learned(features: FeatureFunction, theta: FloatArray, states: FloatArray, normalize: bool, *,
             actions: FloatArray | None = None) -> FloatArray:
    phi = evaluate_features(features, states, actions)
    return (reward_scale(theta) if normalize else 1.0) * (phi @ theta)


def _relabel_replay_buffer(model: OffPolicyAlgorithm, features: FeatureFunction, theta: FloatArray, *,
                           normalize: bool) -> None:
    """Recompute stored SAC rewards with the new θ (they were written under the previous one)."""
    buffer = model.replay_buffer
    if buffer is None:
        return
    size = buffer.buffer_size if buffer.full else buffer.pos
    if size == 0:
        return
    next_obs = np.asarray(buffer.next_observations[:size], dtype=np.float64)
    flat = next_obs.reshape(-1, next_obs.shape[-1])
    actions = None
    if action_dim_of(features):  # SAC stores actions scaled to [-1, 1]; the reward saw the env's actions
        stored = np.asarray(buffer.actions[:size], dtype=np.float64)
        actions = model.policy.unscale_action(stored.reshape(-1, stored.shape[-1]))
    rewards = _learned(features, theta, flat, normalize, actions=actions).reshape(next_obs.shape[:-1])
    buffer.rewards[:size] = rewards.astype(buffer.rewards.dtype)
