"""Learners that normalise observations (``normalize_observations``): real PPO at tiny budgets, the
statistics in checkpoints, a resume that continues them, and the policy that acts on raw observations."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from stable_baselines3.common.vec_env import VecNormalize
from torch import nn

from feature4irl_ros.core.checkpoint import RunDirectory
from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.core.evaluation import collect_episodes, model_policy
from feature4irl_ros.core.experts import ExpertPolicy
from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.core.learners import (
    LearnerConfig,
    LearnerConfigError,
    build_learner,
    make_true_reward_venv,
    with_observation_normalization,
)
from feature4irl_ros.core.maxent import IrlConfig, MaxEntIRL
from feature4irl_ros.core.numpy_policy import compile_actor
from feature4irl_ros.core.obs_stats import OBS_STATS_FILE, frozen_normalizer
from feature4irl_ros.core.perturbation import Condition
from feature4irl_ros.core.transfer import retrain
from feature4irl_ros.errors import MissingFileError

TINY_PPO = {"n_envs": 2, "batch_size": 64, "timesteps_per_epoch": 256, "net_arch": (16, 16),
            "algo_kwargs": {"n_steps": 64, "n_epochs": 2}, "normalize_observations": True}
TINY_IRL = {"num_rollouts": 4, "eval_episodes": 2, "wasserstein_points": 200}
# CartPole's velocities are O(1) and its angle O(0.1): the statistics move visibly within one epoch
PROBE_OBS = np.array([[0.1, -0.5, 0.05, 0.8], [-0.3, 1.2, -0.1, -1.5], [0.0, 0.0, 0.0, 0.0]])


def _demos() -> Demonstrations:
    return collect_episodes(lambda obs: (obs[:, 2] + 0.5 * obs[:, 3] > 0).astype(int), "CartPole-v1", range(6))


def _irl(run_dir: Path, epochs: int) -> MaxEntIRL:
    fs = FeatureSet.from_names(["s1^2", "s2^2", "s3^2"], state_dim=4, env_id="CartPole-v1")
    return MaxEntIRL("CartPole-v1", fs, _demos(), seed=3, run_dir=run_dir,
                     irl=IrlConfig.from_task("CartPole-v1", epochs=epochs, **TINY_IRL),
                     learner=LearnerConfig.from_task("CartPole-v1", **TINY_PPO))


def _stats(epoch_dir: Path) -> dict[str, np.ndarray]:
    raw = json.loads((epoch_dir / OBS_STATS_FILE).read_text())
    return {key: np.asarray(value) for key, value in raw.items()}


def _assert_same_policy(served: ExpertPolicy, model: object, states: np.ndarray) -> None:
    normalizer = frozen_normalizer(model)
    assert normalizer is not None
    np.testing.assert_allclose(normalizer(states), served.normalize(states), rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(model_policy(model, deterministic=True)(states), served.act(states))


def test_the_setting_comes_from_the_table_or_an_override_and_is_checked() -> None:
    assert LearnerConfig.from_task("CartPole-v1").normalize_observations is False
    assert LearnerConfig.from_task("CartPole-v1", normalize_observations=True).to_dict()["normalize_observations"]
    with pytest.raises(LearnerConfigError, match="normalize_observations must be true or false"):
        LearnerConfig(normalize_observations="yes")  # type: ignore[arg-type]
    config = LearnerConfig.from_task("CartPole-v1", normalize_observations=True)
    with pytest.raises(LearnerConfigError, match="with_observation_normalization"):
        build_learner(config, make_true_reward_venv("CartPole-v1", n_envs=1), seed=0)


def test_policy_kwargs_in_the_sb3_arguments_join_the_net_arch() -> None:
    config = LearnerConfig(algo="ppo", n_envs=1, net_arch=(8, 8), algo_kwargs={
        "n_steps": 64, "policy_kwargs": {"activation_fn": "relu", "log_std_init": -2.0}})
    model = build_learner(config, make_true_reward_venv("Pendulum-v1", n_envs=1), seed=0)
    assert model.policy.activation_fn is nn.ReLU and model.policy_kwargs["net_arch"] == [8, 8]
    np.testing.assert_allclose(model.policy.log_std.detach().numpy(), [-2.0])


def test_the_policy_acts_on_raw_observations_with_the_statistics_frozen_when_it_was_made() -> None:
    config = LearnerConfig.from_task("CartPole-v1", **TINY_PPO)
    venv = with_observation_normalization(config, make_true_reward_venv("CartPole-v1", n_envs=2))
    assert isinstance(venv, VecNormalize) and not venv.norm_reward
    model = build_learner(config, venv, seed=0)
    model.learn(256)
    policy, normalizer = model_policy(model, deterministic=True), frozen_normalizer(model)
    assert normalizer is not None
    scaled = venv.normalize_obs(PROBE_OBS)  # SB3's own scaling, the reference
    assert venv.obs_rms.count > 256 and np.abs(scaled - PROBE_OBS).max() > 0.1
    np.testing.assert_array_equal(normalizer(PROBE_OBS).astype(np.float32), scaled)  # SB3 hands float32 on
    states = _demos().states
    expected, _ = model.predict(venv.normalize_obs(states), deterministic=True)
    unscaled, _ = model.predict(states, deterministic=True)
    assert np.any(expected != unscaled)  # so the comparison below can tell whether the scaling was applied
    np.testing.assert_array_equal(policy(states), expected)
    venv.obs_rms.mean = venv.obs_rms.mean + 100.0  # later statistics do not reach a policy made before
    np.testing.assert_array_equal(normalizer(PROBE_OBS).astype(np.float32), scaled)
    np.testing.assert_array_equal(policy(states), expected)
    plain = LearnerConfig.from_task("CartPole-v1", **{**TINY_PPO, "normalize_observations": False})
    assert frozen_normalizer(build_learner(plain, make_true_reward_venv("CartPole-v1", n_envs=2), seed=0)) is None


def test_irl_checkpoints_carry_the_statistics_a_resume_continues_them_and_an_expert_can_serve_them(
        tmp_path: Path) -> None:
    result = _irl(tmp_path / "run", 3).run()
    run = RunDirectory(tmp_path / "run")
    first, second = _stats(tmp_path / "run" / "epoch_0001"), _stats(tmp_path / "run" / "epoch_0002")
    assert first["mean"].shape == (4,) and second["count"] > first["count"] > 256
    # the policy returned (best gap: epoch 2 of 3 with these seeds) acts with its own epoch's statistics,
    # as the file an expert node would load does
    assert result.best_epoch == 2
    served = ExpertPolicy.load(run.load(2).policy_path)
    assert served.obs_rms is not None
    states = _demos().states
    _assert_same_policy(served, result.model, states)
    actor = compile_actor(served, deterministic=True, seed=0)
    assert actor is not None
    np.testing.assert_array_equal(actor.act(states), served.act(states))

    resumed = _irl(tmp_path / "run", 4).run(resume=True)
    assert [h.epoch for h in resumed.history] == [1, 2, 3, 4]
    assert _stats(tmp_path / "run" / "epoch_0004")["count"] > _stats(tmp_path / "run" / "epoch_0003")["count"]
    assert resumed.best_epoch != 4  # so the returned policy is read back from disk
    _assert_same_policy(ExpertPolicy.load(run.load(resumed.best_epoch).policy_path), resumed.model, states)
    (tmp_path / "run" / "epoch_0004" / OBS_STATS_FILE).unlink()
    with pytest.raises(MissingFileError, match=r"epoch_0004/obs_rms\.json' not found"):
        _irl(tmp_path / "run", 5).run(resume=True)


def test_a_transfer_retrain_with_normalised_observations_trains_and_scores() -> None:
    config = LearnerConfig.from_task("CartPole-v1", **TINY_PPO)
    record = retrain("CartPole-v1", config, steps=256, seed=0, condition=Condition(), reward=None)
    assert record["env_steps"] >= 256 and np.isfinite(record["return_mean"])
