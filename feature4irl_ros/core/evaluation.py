"""Rollouts, feature expectations and true-reward evaluation of IRL policies.

Seed ranges (explicit so they can never overlap):

- demonstrations: reset seeds ``[0, EVAL_SEED_BASE)`` (the expert module uses ``seed + i``);
- test episodes: ``EVAL_SEED_BASE + i`` for ``i < MAX_EVAL_EPISODES`` — the same 10 initial
  conditions for every method and run, so results compare;
- IRL training and rollout seeds: ``[TRAIN_SEED_LOW, TRAIN_SEED_HIGH)``, derived from the run seed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from feature4irl_ros.core.demos import Demonstrations, Episode
from feature4irl_ros.core.obs_stats import frozen_normalizer
from feature4irl_ros.core.reward_wrapper import FeatureFunction, action_dim_of, evaluate_features
from feature4irl_ros.core.tasks import make_condition_env, task_settings
from feature4irl_ros.errors import InputError

if TYPE_CHECKING:
    from feature4irl_ros.core.perturbation import Condition

FloatArray = NDArray[np.float64]
Policy = Callable[[FloatArray], NDArray[np.generic]]

EVAL_SEED_BASE = 1_000_000
MAX_EVAL_EPISODES = 1_000
N_TEST_EPISODES = 10
TRAIN_SEED_LOW = 10_000_000
TRAIN_SEED_HIGH = 2**31 - 1


def eval_seeds(n: int = N_TEST_EPISODES) -> list[int]:
    """Reset seeds of the ``n`` held-out test episodes."""
    if not 1 <= n <= MAX_EVAL_EPISODES:
        raise InputError(f"number of test episodes must be in 1..{MAX_EVAL_EPISODES}, got {n}")
    return [EVAL_SEED_BASE + i for i in range(n)]


def train_seeds(run_seed: int, *tags: int, n: int = 1) -> list[int]:
    """``n`` reproducible seeds in ``[TRAIN_SEED_LOW, TRAIN_SEED_HIGH)`` for ``(run_seed, *tags)``."""
    words = np.random.SeedSequence([int(run_seed), *map(int, tags)]).generate_state(n, dtype=np.uint64)
    return [int(TRAIN_SEED_LOW + w % (TRAIN_SEED_HIGH - TRAIN_SEED_LOW)) for w in words]


def check_disjoint_from_eval(demos: Demonstrations) -> None:
    """Raise when a demonstration was recorded from a test initial condition (leaks the test set)."""
    test = set(range(EVAL_SEED_BASE, EVAL_SEED_BASE + MAX_EVAL_EPISODES))
    for index, episode in enumerate(demos):
        seed = episode.metadata.get("reset_seed")
        if seed is not None and int(seed) in test:
            raise InputError(f"demonstration episode {index} used reset seed {seed}, a test seed "
                             f"[{EVAL_SEED_BASE}, {EVAL_SEED_BASE + MAX_EVAL_EPISODES}): record demos with other seeds")


def model_policy(model: object, *, deterministic: bool) -> Policy:
    """Wrap an SB3 model's ``predict`` as ``(N, d) raw obs → (N, ...) actions``.

    A model trained behind ``VecNormalize`` acts on the observations scaled by its statistics as they
    are now (frozen: training the model further does not change this policy's scaling)."""
    predict = model.predict  # type: ignore[attr-defined]
    normalize = frozen_normalizer(model)

    def act(obs: FloatArray) -> NDArray[np.generic]:
        actions, _ = predict(obs if normalize is None else normalize(obs), deterministic=deterministic)
        return np.asarray(actions)

    return act


def random_policy(env_id: str, seed: int) -> Policy:
    """Uniform random actions of ``env_id``'s action space from one seeded generator: ``(N, d) → (N, ...)``."""
    import gymnasium as gym

    env = make_condition_env(env_id)
    space = env.action_space
    env.close()
    rng = np.random.default_rng(seed)

    def act(obs: NDArray[np.float64]) -> NDArray[np.generic]:
        n = len(obs)
        if isinstance(space, gym.spaces.Discrete):
            return space.start + rng.integers(int(space.n), size=n)
        if isinstance(space, gym.spaces.Box):
            return rng.uniform(space.low, space.high, size=(n, *space.shape)).astype(space.dtype)
        raise InputError(f"random policy: {env_id} has action space {space}; only Discrete and Box are supported")

    return act


def normalised_score(value: float, random: float, expert_nominal: float) -> float | None:
    """(value − random) / (expert nominal − random): 0 = the random policy, 1 = the expert at home."""
    span = expert_nominal - random
    return None if not np.isfinite(span) or abs(span) < 1e-9 else float((value - random) / span)


def collect_episodes(policy: Policy, env_id: str, seeds: Sequence[int], *, n_parallel: int = 8,
                     torch_seed: int | None = None, condition: Condition | None = None) -> Demonstrations:
    """The one rollout loop: a full episode per reset seed, in the order of ``seeds``, ``n_parallel`` envs
    stepped as a batch (one policy call per step; a slot starts the next seed when its episode ends).

    ``torch_seed``: seeds stochastic SB3 actions in a forked torch generator (None: the caller's). Episodes
    hold every state including the final one, one action/reward per step and ``metadata``
    ``{"episode": i, "reset_seed": seeds[i]}``, the layout the bag reader produces from a recording.
    ``condition``: run in changed dynamics / start states (None: the nominal env).
    """
    import torch

    if len(seeds) == 0:
        raise InputError("no seeds given: pass one reset seed per episode to collect")
    seeds = [int(seed) for seed in seeds]
    envs = [make_condition_env(env_id, condition) for _ in range(max(1, min(int(n_parallel), len(seeds))))]
    finished: dict[int, Episode] = {}
    # slot -> (episode index, states, actions, rewards)
    running: dict[int, tuple[int, list[FloatArray], list[FloatArray], list[float]]] = {}
    next_episode = 0

    def start(slot: int) -> None:
        nonlocal next_episode
        obs, _ = envs[slot].reset(seed=seeds[next_episode])
        envs[slot].action_space.seed(seeds[next_episode])
        running[slot] = (next_episode, [np.asarray(obs, dtype=np.float64)], [], [])
        next_episode += 1

    with torch.random.fork_rng(enabled=torch_seed is not None):
        if torch_seed is not None:
            torch.manual_seed(torch_seed)
        try:
            for slot in range(len(envs)):
                start(slot)
            while running:
                slots = sorted(running)
                actions = policy(np.stack([running[slot][1][-1] for slot in slots]))
                for slot, action in zip(slots, actions, strict=True):
                    index, states, acts, rewards = running[slot]
                    obs, reward, terminated, truncated, _ = envs[slot].step(action)
                    acts.append(np.atleast_1d(np.asarray(action, dtype=np.float64)))
                    rewards.append(float(reward))
                    states.append(np.asarray(obs, dtype=np.float64))
                    if terminated or truncated:
                        finished[index] = Episode(states=np.array(states), actions=np.array(acts),
                                                  rewards=np.array(rewards), terminated=bool(terminated),
                                                  truncated=bool(truncated),
                                                  metadata={"episode": index, "reset_seed": seeds[index]})
                        del running[slot]
                        if next_episode < len(seeds):
                            start(slot)
        finally:
            for env in envs:
                env.close()
    episodes = tuple(finished[i] for i in range(len(seeds)))
    names = tuple(task_settings(env_id).get("state_names") or ())
    return Demonstrations(episodes, names if len(names) == episodes[0].state_dim else (), env_id)


def feature_expectations(features: FeatureFunction, demos: Demonstrations, *,
                         gamma: float | None = None) -> FloatArray:
    """``(k,)`` mean over episodes of ``Σ_t γ^t φ(s_t)`` over all states (γ = 1 when ``gamma`` is None).

    Action features sum over the actions taken in those states (none in an episode's final state).
    """
    if int(features.state_dim) != demos.state_dim:
        raise InputError(f"feature set {features.id[:12]} expects states of size {features.state_dim}, "
                         f"the trajectories have {demos.state_dim}: use features selected for this task")
    actions = demos.actions_per_state() if action_dim_of(features) else None
    phi = evaluate_features(features, demos.states, actions)
    if gamma is not None:
        phi = phi * (float(gamma) ** demos.step_index())[:, None]
    sums = np.zeros((len(demos), phi.shape[1]))
    np.add.at(sums, demos.episode_index(), phi)
    return sums.mean(axis=0)


@dataclass(frozen=True)
class EvalResult:
    """True-reward returns of a policy on explicit reset seeds."""

    returns: FloatArray
    seeds: tuple[int, ...]

    @property
    def mean(self) -> float:
        return float(np.mean(self.returns))

    @property
    def std(self) -> float:
        return float(np.std(self.returns))


def evaluate_policy(policy: Policy, env_id: str, *, n_episodes: int = N_TEST_EPISODES,
                    n_parallel: int = 10, condition: Condition | None = None) -> tuple[EvalResult, Demonstrations]:
    """The one evaluator: ``policy`` with the TRUE env reward on the held-out test seeds
    (:func:`eval_seeds`), in ``condition`` (None: nominal); returns and the episodes."""
    seeds = eval_seeds(n_episodes)
    episodes = collect_episodes(policy, env_id, seeds, n_parallel=n_parallel, condition=condition)
    return EvalResult(episodes.true_returns(), tuple(seeds)), episodes


def projection_2d(expert_states: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(mean (d,), scale (d,), axes (d, 2))``: PCA of the z-scored expert states, top two components.

    States are z-scored with the expert mean/std (std 0 → 1) so units do not pick the axes.
    """
    mean = expert_states.mean(axis=0)
    scale = expert_states.std(axis=0)
    scale = np.where(scale > 1e-12, scale, 1.0)
    z = (expert_states - mean) / scale
    if z.shape[1] == 1:
        return mean, scale, np.array([[1.0, 0.0]])
    _, _, vt = np.linalg.svd(z - z.mean(axis=0), full_matrices=False)
    axes = vt[:2].T
    return mean, scale, axes


def wasserstein_2d(expert_states: FloatArray, learner_states: FloatArray, *, max_points: int = 1000,
                   seed: int = 0) -> float:
    """Exact 1-Wasserstein distance (Euclidean cost) between expert and learner states in 2-D.

    Projection: :func:`projection_2d` fitted on the expert states only, applied to both sets. Each set
    is subsampled (seeded) to ``n = min(max_points, len(expert), len(learner))`` points; with equal
    uniform weights the optimal transport plan is a permutation, solved exactly by
    ``scipy.optimize.linear_sum_assignment``.
    """
    from scipy.optimize import linear_sum_assignment
    from scipy.spatial.distance import cdist

    expert_states = np.asarray(expert_states, dtype=np.float64)
    learner_states = np.asarray(learner_states, dtype=np.float64)
    if expert_states.shape[1] != learner_states.shape[1]:
        raise InputError(f"expert states have {expert_states.shape[1]} entries, learner states "
                         f"{learner_states.shape[1]}: compare states of the same task")
    mean, scale, axes = projection_2d(expert_states)
    rng = np.random.default_rng(seed)
    n = min(max_points, len(expert_states), len(learner_states))
    a = expert_states[rng.choice(len(expert_states), n, replace=False)]
    b = learner_states[rng.choice(len(learner_states), n, replace=False)]
    pa = ((a - mean) / scale) @ axes
    pb = ((b - mean) / scale) @ axes
    cost = cdist(pa, pb)
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].mean())


def plot_history(history: Sequence[object], path: str, *, threshold: float | None = None,
                 expert_return: float | None = None, title: str = "") -> None:
    """PNG with true return per epoch (rollouts and test episodes, mean ± std) and the 2-D Wasserstein distance.

    ``history``: :class:`~feature4irl_ros.core.maxent.EpochStats` (any objects with those attributes).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    epochs = np.array([h.epoch for h in history])  # type: ignore[attr-defined]

    def series(name: str) -> FloatArray:
        return np.array([getattr(h, name) for h in history], dtype=np.float64)

    fig, (ax_ret, ax_w) = plt.subplots(1, 2, figsize=(10, 3.8))
    for prefix, label in (("true_return", "rollouts (train seeds)"), ("eval_return", "test seeds")):
        mean, std = series(f"{prefix}_mean"), series(f"{prefix}_std")
        if np.all(np.isnan(mean)):
            continue
        ax_ret.plot(epochs, mean, marker="o", ms=3, label=label)
        ax_ret.fill_between(epochs, mean - std, mean + std, alpha=0.2)
    if threshold is not None:
        ax_ret.axhline(threshold, color="k", ls="--", lw=1, label="threshold")
    if expert_return is not None:
        ax_ret.axhline(expert_return, color="g", ls=":", lw=1, label="expert")
    ax_ret.set(xlabel="IRL epoch", ylabel="true return", title=title or "true return per epoch")
    ax_ret.legend(fontsize=8)
    ax_w.plot(epochs, series("wasserstein"), marker="o", ms=3, color="tab:red")
    ax_w.set(xlabel="IRL epoch", ylabel="W1 (PCA-2D, expert z-units)", title="expert vs learner states")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
