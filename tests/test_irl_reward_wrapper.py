"""The learned-reward VecEnv wrapper: θᵀφ(s') per env of a batch, terminal states, θ swaps, bounded scale."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.core.reward_wrapper import (
    LearnedRewardVecEnv,
    RewardModelError,
    reward_scale,
    with_constant,
)
from feature4irl_ros.core.tasks import make_env

NAMES = ["s1^2", "s1*s3", "s3^2", "s2^2"]


def _venv(n: int = 4, seed: int = 3) -> DummyVecEnv:
    venv = DummyVecEnv([lambda: make_env("CartPole-v1") for _ in range(n)])
    venv.seed(seed)
    return venv


def _phi(states: np.ndarray) -> np.ndarray:
    s = np.atleast_2d(states)
    return np.stack([s[:, 1] ** 2, s[:, 1] * s[:, 3], s[:, 3] ** 2, s[:, 2] ** 2], axis=1)


def test_reward_is_theta_phi_of_next_state_for_every_env_including_terminal() -> None:
    fs = FeatureSet.from_names(NAMES, state_dim=4)
    theta = np.array([0.3, -0.2, 0.5, 0.1])  # norm < 1: scale is exactly 1
    env = LearnedRewardVecEnv(_venv(), fs, theta)
    env.reset()
    rng = np.random.default_rng(0)
    terminal_checked = 0
    for _ in range(120):
        obs, rewards, dones, infos = env.step(rng.integers(0, 2, size=4))
        for i in range(4):
            next_state = infos[i]["terminal_observation"] if dones[i] else obs[i]
            assert rewards[i] == pytest.approx(float(_phi(next_state)[0] @ theta), rel=1e-5, abs=1e-7)
            if dones[i]:
                terminal_checked += 1
                # SB3 returned the reset observation; the reward must not be computed from it
                assert not np.allclose(obs[i], infos[i]["terminal_observation"])
    assert terminal_checked >= 4


def test_true_and_learned_episode_returns_are_labelled_apart() -> None:
    fs = FeatureSet.from_names(NAMES, state_dim=4)
    theta = np.array([0.3, -0.2, 0.5, 0.1])
    env = LearnedRewardVecEnv(_venv(2), fs, theta)
    env.reset()
    learned_sum = np.zeros(2)
    seen = 0
    while seen < 3:
        _, rewards, dones, infos = env.step(np.array([0, 1]))
        learned_sum += rewards
        for i in np.flatnonzero(dones):
            info = infos[i]
            # CartPole's true reward is +1 per step: the true return is the episode length
            assert info["true_episode_return"] == info["episode_length"]
            assert info["learned_episode_return"] == pytest.approx(learned_sum[i], rel=1e-4)
            assert info["learned_episode_return"] != info["true_episode_return"]
            learned_sum[i] = 0.0
            seen += 1
        assert all(info["true_reward"] == 1.0 for info in infos)


def test_theta_replaced_mid_run_takes_effect_on_next_step() -> None:
    fs = FeatureSet.from_names(NAMES, state_dim=4)
    env = LearnedRewardVecEnv(_venv(3), fs, np.array([0.1, 0.1, 0.1, 0.1]))
    env.reset()
    env.step(np.zeros(3, dtype=int))
    new_theta = np.array([-0.5, 0.0, 0.0, 0.7])
    env.set_theta(new_theta)
    obs, rewards, dones, infos = env.step(np.ones(3, dtype=int))
    for i in range(3):
        next_state = infos[i]["terminal_observation"] if dones[i] else obs[i]
        assert rewards[i] == pytest.approx(float(_phi(next_state)[0] @ new_theta), rel=1e-5, abs=1e-7)
        assert rewards[i] != pytest.approx(float(_phi(next_state)[0] @ np.full(4, 0.1)), rel=1e-3)


def test_reward_scale_is_bounded_for_large_theta() -> None:
    fs = FeatureSet.from_names(NAMES, state_dim=4)
    big = np.array([600.0, -800.0, 0.0, 0.0])  # ‖θ‖ = 1000
    assert reward_scale(big) == pytest.approx(1e-3)
    assert reward_scale(np.array([0.1, 0.2])) == 1.0
    env = LearnedRewardVecEnv(_venv(2), fs, big)
    env.reset()
    rng = np.random.default_rng(1)
    for _ in range(50):
        obs, rewards, dones, infos = env.step(rng.integers(0, 2, size=2))
        for i in range(2):
            s = infos[i]["terminal_observation"] if dones[i] else obs[i]
            phi = _phi(s)[0]
            assert rewards[i] == pytest.approx(float(phi @ big) / 1000.0, rel=1e-5, abs=1e-7)
            assert abs(rewards[i]) <= np.linalg.norm(phi) + 1e-6  # Cauchy-Schwarz with unit-norm θ
    unscaled = LearnedRewardVecEnv(_venv(2), fs, big, normalize=False)
    assert unscaled.scale == 1.0 and env.scale == pytest.approx(1e-3)


def test_constant_feature_is_appended_once() -> None:
    fs = FeatureSet.from_names(NAMES, state_dim=4)
    augmented = with_constant(fs)
    assert augmented.names == (*fs.names, "1")
    assert augmented.state_dim == 4 and augmented.id != fs.id
    states = np.random.default_rng(0).normal(size=(5, 4))
    np.testing.assert_array_equal(augmented(states)[:, -1], np.ones(5))
    np.testing.assert_allclose(augmented(states)[:, :-1], fs(states))
    already = FeatureSet.from_names(["s0", "1"], state_dim=4)
    assert with_constant(already) is already


def test_wrong_state_size_and_bad_theta_are_clear_errors() -> None:
    fs3 = FeatureSet.from_names(["s0", "s2^2"], state_dim=3)
    with pytest.raises(RewardModelError, match=r"size 3.*observes 4"):
        LearnedRewardVecEnv(_venv(1), fs3, np.zeros(2))
    fs = FeatureSet.from_names(NAMES, state_dim=4)
    with pytest.raises(RewardModelError, match="3 weights for 4 features"):
        LearnedRewardVecEnv(_venv(1), fs, np.zeros(3))
    env = LearnedRewardVecEnv(_venv(1), fs, np.zeros(4))
    with pytest.raises(RewardModelError, match="not finite"):
        env.set_theta([0.0, np.nan, 0.0, 0.0])
