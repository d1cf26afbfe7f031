"""Learner settings from the task table, overrides, and algo/action-space mismatches."""

from __future__ import annotations

import pytest

from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.core.learners import LearnerConfig, LearnerConfigError, build_learner, make_reward_venv
from feature4irl_ros.core.tasks import task_settings


def test_table_values_and_overrides() -> None:
    table = task_settings("CartPole-v1")["irl"]
    config = LearnerConfig.from_task("CartPole-v1")
    assert (config.algo, config.n_envs, config.gamma, config.batch_size) == (
        table["algo"], table["n_envs"], table["gamma"], table["batch_size"])
    assert config.net_arch == tuple(table["net_arch"])
    assert config.retrain == "warm"
    over = LearnerConfig.from_task("CartPole-v1", gamma=0.5, retrain="fresh", algo_kwargs={"n_steps": 16})
    assert over.gamma == 0.5 and over.retrain == "fresh"
    assert over.algo_kwargs["n_steps"] == 16 and "n_epochs" in over.algo_kwargs  # merged, not replaced
    assert LearnerConfig.from_task("Pendulum-v1").algo == "sac"


def test_unknown_settings_are_rejected() -> None:
    with pytest.raises(LearnerConfigError, match="unknown learner setting"):
        LearnerConfig.from_task("CartPole-v1", n_step=8)
    with pytest.raises(LearnerConfigError, match="retrain mode"):
        LearnerConfig(retrain="lukewarm")
    with pytest.raises(LearnerConfigError, match="algo"):
        LearnerConfig(algo="dqn")


def test_discrete_continuous_mismatch_is_a_clear_error() -> None:
    fs = FeatureSet.from_names(["s0^2"], state_dim=4)
    venv = make_reward_venv("CartPole-v1", fs, [0.5], n_envs=1)
    with pytest.raises(LearnerConfigError, match="SAC needs continuous"):
        build_learner(LearnerConfig(algo="sac"), venv, seed=0)
    fs3 = FeatureSet.from_names(["s0^2"], state_dim=3)
    venv3 = make_reward_venv("Pendulum-v1", fs3, [0.5], n_envs=1)
    ppo = build_learner(LearnerConfig(algo="ppo"), venv3, seed=0)  # PPO on Box actions (the MuJoCo robots)
    assert ppo.action_space.shape == (1,)
    model = build_learner(LearnerConfig.from_task("CartPole-v1", n_envs=1, batch_size=64), venv, seed=0)
    assert model.policy_kwargs["net_arch"] == [96, 96] and model.gamma == 0.97
