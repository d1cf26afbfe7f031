"""Seed ranges, rollouts, feature expectations, the 2-D Wasserstein distance and plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.core.evaluation import (
    EVAL_SEED_BASE,
    MAX_EVAL_EPISODES,
    TRAIN_SEED_HIGH,
    TRAIN_SEED_LOW,
    check_disjoint_from_eval,
    collect_episodes,
    eval_seeds,
    evaluate_policy,
    feature_expectations,
    plot_history,
    train_seeds,
    wasserstein_2d,
)
from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.errors import InputError


def test_eval_seeds_never_overlap_training_or_demo_seeds() -> None:
    test = set(eval_seeds(MAX_EVAL_EPISODES))
    assert eval_seeds() == list(range(EVAL_SEED_BASE, EVAL_SEED_BASE + 10))
    training = {s for run in range(5) for epoch in range(50) for tag in (1, 2, 3, 4)
                for s in train_seeds(run, tag, epoch, n=20)}
    assert training.isdisjoint(test)
    assert all(TRAIN_SEED_LOW <= s < TRAIN_SEED_HIGH for s in training)
    assert max(test) < TRAIN_SEED_LOW  # demo seeds (< EVAL_SEED_BASE) < test seeds < training seeds
    assert train_seeds(0, 4, 1, n=3) == train_seeds(0, 4, 1, n=3) != train_seeds(1, 4, 1, n=3)


def test_demos_recorded_from_test_seeds_are_rejected() -> None:
    episodes = collect_episodes(lambda obs: np.zeros(len(obs), dtype=int), "CartPole-v1", [EVAL_SEED_BASE + 3])
    with pytest.raises(InputError, match="test seed"):
        check_disjoint_from_eval(episodes)
    check_disjoint_from_eval(collect_episodes(lambda obs: np.zeros(len(obs), dtype=int), "CartPole-v1", [7]))


def test_collect_episodes_runs_each_seed_to_its_end_in_order() -> None:
    seeds = [11, 12, 13, 14, 15]
    demos = collect_episodes(lambda obs: (obs[:, 2] > 0).astype(int), "CartPole-v1", seeds, n_parallel=2)
    assert [ep.metadata["reset_seed"] for ep in demos] == seeds
    for ep in demos:
        assert ep.terminated or ep.truncated
        assert ep.actions is not None and ep.actions.shape[0] == ep.length - 1
        assert ep.true_return == ep.length - 1  # +1 per CartPole step
    again = collect_episodes(lambda obs: (obs[:, 2] > 0).astype(int), "CartPole-v1", seeds, n_parallel=5)
    np.testing.assert_array_equal(demos.states, again.states)  # batching does not change episodes


def test_evaluate_policy_uses_true_reward_on_test_seeds() -> None:
    result, episodes = evaluate_policy(lambda obs: (obs[:, 2] + obs[:, 3] > 0).astype(int), "CartPole-v1",
                                       n_episodes=3)
    assert result.seeds == (EVAL_SEED_BASE, EVAL_SEED_BASE + 1, EVAL_SEED_BASE + 2)
    np.testing.assert_array_equal(result.returns, episodes.lengths - 1)
    assert result.mean == pytest.approx(np.mean(episodes.lengths - 1))


def test_feature_expectations_sum_and_discount() -> None:
    states = [np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([[0.0, 1.0], [1.0, 1.0], [2.0, 1.0]])]
    demos = Demonstrations.from_arrays(states)
    fs = FeatureSet.from_names(["s0", "s1^2", "1"], state_dim=2)
    np.testing.assert_allclose(feature_expectations(fs, demos), [(4 + 3) / 2, (20 + 3) / 2, (2 + 3) / 2])
    gamma = 0.5
    expected_s0 = ((1 + 0.5 * 3) + (0 + 0.5 * 1 + 0.25 * 2)) / 2
    assert feature_expectations(fs, demos, gamma=gamma)[0] == pytest.approx(expected_s0)
    with pytest.raises(InputError, match="size 3"):
        feature_expectations(FeatureSet.from_names(["s0"], state_dim=3), demos)


def test_wasserstein_2d_zero_for_same_states_and_grows_with_shift() -> None:
    rng = np.random.default_rng(0)
    expert = rng.normal(size=(500, 4))
    assert wasserstein_2d(expert, expert) == pytest.approx(0.0, abs=1e-12)
    near = wasserstein_2d(expert, expert + 0.1)
    far = wasserstein_2d(expert, expert + 2.0)
    assert 0 < near < far
    with pytest.raises(InputError, match="same task"):
        wasserstein_2d(expert, expert[:, :3])


def test_plot_history_writes_png(tmp_path: Path) -> None:
    from feature4irl_ros.core.maxent import EpochStats

    history = [EpochStats(epoch=e, feature_names=("s0", "1"), theta=(0.1, 0.2), theta_before=(0.0, 0.1),
                          gap=(1.0, 2.0), gap_norm=2.2, learning_rate=0.2, reward_scale=1.0,
                          true_return_mean=10.0 * e, true_return_std=1.0, learned_return_mean=1.0,
                          eval_return_mean=9.0 * e, eval_return_std=2.0, wasserstein=1.0 / e, env_steps=100 * e,
                          train_s=1.0, wall_s=2.0 * e) for e in (1, 2, 3)]
    path = tmp_path / "history.png"
    plot_history(history, str(path), threshold=475.0, expert_return=500.0)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
