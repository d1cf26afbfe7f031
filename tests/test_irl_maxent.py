"""The MaxEnt IRL loop with real PPO/SAC at tiny budgets: checkpoints, resume after a kill, bad input."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from feature4irl_ros.core.checkpoint import CheckpointError, RunDirectory
from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.core.evaluation import collect_episodes
from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.core.learners import LearnerConfig, LearnerConfigError
from feature4irl_ros.core.maxent import (
    EpochStats,
    IrlConfig,
    IrlDivergenceError,
    MaxEntIRL,
    ascent_step,
    returned_reward,
)
from feature4irl_ros.errors import InputError

CARTPOLE_NAMES = ["s1^2", "s1*s3", "s3^2", "s2^2"]
TINY_IRL = {"num_rollouts": 4, "eval_episodes": 2, "wasserstein_points": 200}
TINY_PPO = {"n_envs": 2, "batch_size": 64, "timesteps_per_epoch": 256, "net_arch": (16, 16),
            "algo_kwargs": {"n_steps": 64, "n_epochs": 2}}


def _cartpole_demos() -> Demonstrations:
    # a simple balancing controller stands in for the expert (seeds 0..5, below the test-seed range)
    return collect_episodes(lambda obs: (obs[:, 2] + 0.5 * obs[:, 3] > 0).astype(int), "CartPole-v1", range(6))


def _irl(run_dir: Path | None, epochs: int, **kwargs: object) -> MaxEntIRL:
    fs = FeatureSet.from_names(CARTPOLE_NAMES, state_dim=4, env_id="CartPole-v1")
    return MaxEntIRL("CartPole-v1", fs, _cartpole_demos(), seed=7, run_dir=run_dir,
                     irl=IrlConfig.from_task("CartPole-v1", epochs=epochs, **TINY_IRL),
                     learner=LearnerConfig.from_task("CartPole-v1", **TINY_PPO), **kwargs)  # type: ignore[arg-type]


def test_ascent_step_goes_uphill() -> None:
    theta = np.zeros(2)
    gap = np.array([3.0, -1.0])  # expert sees more of feature 0, less of feature 1
    np.testing.assert_allclose(ascent_step(theta, gap, 0.5, rule="raw", mu_expert=np.ones(2)), [1.5, -0.5])
    relative = ascent_step(theta, gap, 0.5, rule="relative", mu_expert=np.array([30.0, 40.0]))
    np.testing.assert_allclose(relative, [0.03, -0.01])


def _epoch(epoch: int, theta_before: tuple[float, ...], scale: float, gap_norm: float) -> EpochStats:
    return EpochStats(epoch=epoch, feature_names=("s0", "1"), theta=theta_before, theta_before=theta_before,
                      gap=(0.0, 0.0), gap_norm=gap_norm, learning_rate=0.2, reward_scale=scale,
                      true_return_mean=0.0, true_return_std=0.0, learned_return_mean=0.0, eval_return_mean=0.0,
                      eval_return_std=0.0, wasserstein=0.0, env_steps=epoch, train_s=0.0, wall_s=float(epoch))


def test_returned_reward_is_the_best_gap_epochs_or_the_mean_of_every_epochs_reward() -> None:
    history = [_epoch(1, (0.0, 0.0), 1.0, 5.0), _epoch(2, (2.0, -4.0), 0.5, 1.0), _epoch(3, (3.0, 3.0), 0.25, 2.0)]
    assert returned_reward(history, 2, "best_gap") == ((2.0, -4.0), 0.5)
    # the mean of scale_k · θ_k over epochs 1-3: ((0 + 1 + 0.75) / 3, (0 - 2 + 0.75) / 3), scale 1
    theta, scale = returned_reward(history, 2, "epoch_mean")
    np.testing.assert_allclose(theta, [1.75 / 3, -1.25 / 3])
    assert scale == 1.0
    with pytest.raises(InputError, match="epoch 7 is not in the run's history"):
        returned_reward(history, 7, "best_gap")
    with pytest.raises(InputError, match=r"returned_reward 'last'.*best_gap, epoch_mean"):
        IrlConfig(returned_reward="last")
    with pytest.raises(InputError, match="no finished epoch"):
        returned_reward([], 0, "epoch_mean")
    assert IrlConfig.from_task("Acrobot-v1").returned_reward == "epoch_mean"  # the task table's setting is read
    assert IrlConfig.from_task("CartPole-v1").returned_reward == "best_gap"


def test_two_epoch_ppo_loop_writes_checkpoints_and_reports(tmp_path: Path) -> None:
    reports: list[int] = []
    phases: list[str] = []
    irl = _irl(tmp_path / "run", 2, on_epoch=lambda s: reports.append(s.epoch),
               on_phase=lambda phase, epoch: phases.append(phase))
    result = irl.run()
    assert reports == [1, 2] and phases[:3] == ["training", "rollouts", "update"]
    assert irl.features.names == (*CARTPOLE_NAMES, "1")  # constant feature added by default
    assert len(result.theta) == 5 and not result.stopped
    first = result.history[0]
    initial = irl.initial_theta()
    assert np.all(np.abs(initial) <= 1.0)
    np.testing.assert_allclose(first.theta_before, initial)
    np.testing.assert_allclose(first.theta, initial + 0.2 * np.array(first.gap))  # Table I α = 0.2, uphill
    assert result.history[1].learning_rate == pytest.approx(0.2 * 0.97)
    assert result.history[1].env_steps > first.env_steps >= 256
    run = RunDirectory(tmp_path / "run")
    assert run.latest_epoch() == 2
    ckpt = run.load()
    np.testing.assert_allclose(ckpt.state["theta"], result.theta)
    assert ckpt.policy_path.is_file() and {"python", "numpy", "torch"} <= set(ckpt.rng)
    assert len(ckpt.state["history"]) == 2 and ckpt.state["mu_learner"]
    assert not list((tmp_path / "run").glob(".tmp-*"))
    # the returned policy is the one whose rollouts matched the expert best (smallest gap)
    best = min(result.history, key=lambda h: h.gap_norm).epoch
    assert result.best_epoch == best
    # by default the reward handed on is the one the returned policy trained on
    best_stats = result.history[best - 1]
    assert result.reward_theta == best_stats.theta_before and result.reward_scale == best_stats.reward_scale
    import torch
    from stable_baselines3 import PPO

    saved = PPO.load(run.load(best).policy_path, device="cpu").policy.state_dict()
    for name, value in result.model.policy.state_dict().items():
        assert torch.equal(value, saved[name]), name


@pytest.mark.slow
def test_two_epoch_sac_loop_on_pendulum(tmp_path: Path) -> None:
    demos = collect_episodes(lambda obs: np.clip(-2.0 * obs[:, 2:3], -2, 2), "Pendulum-v1", range(3))
    fs = FeatureSet.from_names(["s0", "s1^2", "s2^2"], state_dim=3, env_id="Pendulum-v1")
    irl = MaxEntIRL("Pendulum-v1", fs, demos, seed=1, run_dir=tmp_path / "sac",
                    irl=IrlConfig.from_task("Pendulum-v1", epochs=2, num_rollouts=2, eval_episodes=1,
                                            wasserstein_points=100),
                    learner=LearnerConfig.from_task("Pendulum-v1", n_envs=1, timesteps_per_epoch=150,
                                                    net_arch=(16, 16), algo_kwargs={"learning_starts": 50}))
    result = irl.run()
    assert [h.epoch for h in result.history] == [1, 2]
    assert result.history[-1].true_return_mean < 0  # Pendulum's true reward is never positive
    ckpt = RunDirectory(tmp_path / "sac").load()
    assert ckpt.replay_buffer_path is not None and ckpt.replay_buffer_path.is_file()
    assert result.model.replay_buffer is not None and result.model.replay_buffer.pos == 300
    # the replay buffer was relabelled with the θ of epoch 2 before training on it
    buffer = result.model.replay_buffer
    from feature4irl_ros.core.reward_wrapper import learned_reward

    expected = learned_reward(irl.features, np.array(result.history[1].theta_before),
                              buffer.next_observations[:300, 0].astype(np.float64))
    np.testing.assert_allclose(buffer.rewards[:300, 0], expected, rtol=1e-5, atol=1e-6)


_KILL_AFTER_EPOCH_2 = """
import os, signal, sys
sys.path.insert(0, {tests!r})
from test_irl_maxent import _irl
from pathlib import Path
def on_epoch(stats):
    if stats.epoch == 2:
        os.kill(os.getpid(), signal.SIGKILL)
_irl(Path({run!r}), 5, on_epoch=on_epoch).run()
"""


@pytest.mark.slow
def test_killed_after_epoch_2_and_resumed_equals_uninterrupted_run(tmp_path: Path) -> None:
    uninterrupted = _irl(tmp_path / "full", 3).run()
    code = _KILL_AFTER_EPOCH_2.format(tests=str(Path(__file__).parent), run=str(tmp_path / "killed"))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=240)
    assert proc.returncode == -9, proc.stderr[-2000:]
    assert RunDirectory(tmp_path / "killed").latest_epoch() == 2
    np.random.seed(12345)  # the resume must restore every RNG itself, whatever state this process is in
    resumed = _irl(tmp_path / "killed", 3).run(resume=True)
    assert [h.epoch for h in resumed.history] == [1, 2, 3]
    np.testing.assert_array_equal(resumed.history[1].theta, uninterrupted.history[1].theta)
    np.testing.assert_array_equal(resumed.theta, uninterrupted.theta)
    assert resumed.history[2].env_steps == uninterrupted.history[2].env_steps


def test_resume_refuses_a_different_run(tmp_path: Path) -> None:
    _irl(tmp_path / "run", 1).run()
    fs = FeatureSet.from_names(["s0^2", "s2^2"], state_dim=4, env_id="CartPole-v1")
    other = MaxEntIRL("CartPole-v1", fs, _cartpole_demos(), seed=7, run_dir=tmp_path / "run",
                      irl=IrlConfig.from_task("CartPole-v1", epochs=2, **TINY_IRL),
                      learner=LearnerConfig.from_task("CartPole-v1", **TINY_PPO))
    with pytest.raises(CheckpointError, match="different run"):
        other.run(resume=True)
    with pytest.raises(CheckpointError, match="already has checkpoints"):
        _irl(tmp_path / "run", 2).run()


def test_resume_accepts_a_checkpoint_that_predates_a_default_setting(tmp_path: Path) -> None:
    _irl(tmp_path / "run", 1).run()
    spec_path = tmp_path / "run" / "run.json"
    spec = json.loads(spec_path.read_text())
    assert spec["irl"]["theta_init"] == "uniform"  # CartPole runs the default init
    del spec["irl"]["theta_init"]  # as written before theta_init existed
    spec_path.write_text(json.dumps(spec))
    resumed = _irl(tmp_path / "run", 2).run(resume=True)
    assert [h.epoch for h in resumed.history] == [1, 2]
    # returned_reward changes no epoch, so a finished run resumes under the other rule and hands on the mean
    fs = FeatureSet.from_names(CARTPOLE_NAMES, state_dim=4, env_id="CartPole-v1")
    averaged = MaxEntIRL("CartPole-v1", fs, _cartpole_demos(), seed=7, run_dir=tmp_path / "run",
                         irl=IrlConfig.from_task("CartPole-v1", epochs=2, returned_reward="epoch_mean", **TINY_IRL),
                         learner=LearnerConfig.from_task("CartPole-v1", **TINY_PPO)).run(resume=True)
    assert averaged.history == resumed.history
    mean = np.mean([h.reward_scale * np.array(h.theta_before) for h in resumed.history], axis=0)
    np.testing.assert_allclose(averaged.reward_theta, mean)
    assert averaged.reward_scale == 1.0 and averaged.reward_theta != resumed.reward_theta
    spec = json.loads(spec_path.read_text())
    spec["irl"]["theta_init"] = "zero"  # a checkpoint that really ran another init
    spec_path.write_text(json.dumps(spec))
    with pytest.raises(CheckpointError, match=r"different run \(differs in \['irl'\]\)"):
        _irl(tmp_path / "run", 3).run(resume=True)


class _NanAfterArmed:
    """Real features that turn NaN once ``armed`` is set (a fault in the middle of a run)."""

    def __init__(self) -> None:
        self.inner = FeatureSet.from_names(CARTPOLE_NAMES, state_dim=4, env_id="CartPole-v1")
        self.armed = threading.Event()
        self.names, self.state_dim, self.id = self.inner.names, self.inner.state_dim, self.inner.id + "-nan"

    def __call__(self, states: np.ndarray) -> np.ndarray:
        phi = self.inner(states)
        return np.full_like(phi, np.nan) if self.armed.is_set() else phi


def test_non_finite_gap_is_a_clear_error_and_keeps_last_good_checkpoint(tmp_path: Path) -> None:
    features = _NanAfterArmed()

    def arm(phase: str, epoch: int) -> None:
        if epoch == 2 and phase == "rollouts":
            features.armed.set()

    irl = MaxEntIRL("CartPole-v1", features, _cartpole_demos(), seed=7, run_dir=tmp_path / "run", on_phase=arm,
                    irl=IrlConfig.from_task("CartPole-v1", epochs=3, **TINY_IRL),
                    learner=LearnerConfig.from_task("CartPole-v1", **TINY_PPO))
    with pytest.raises(IrlDivergenceError, match=r"gap became non-finite at epoch 2.*last good checkpoint"):
        irl.run()
    run = RunDirectory(tmp_path / "run")
    assert run.latest_epoch() == 1
    assert np.all(np.isfinite(run.load().state["theta"]))


def test_bad_input_is_rejected_before_training() -> None:
    demos = _cartpole_demos()
    fs3 = FeatureSet.from_names(["s0", "s1^2"], state_dim=3)
    with pytest.raises(InputError, match=r"size 3.*observes 4"):
        MaxEntIRL("CartPole-v1", fs3, demos, seed=0)
    fs = FeatureSet.from_names(CARTPOLE_NAMES, state_dim=4)
    with pytest.raises(LearnerConfigError, match="SAC needs continuous"):
        MaxEntIRL("CartPole-v1", fs, demos, seed=0, learner=LearnerConfig(algo="sac"))
    with pytest.raises(InputError, match="step_rule"):
        IrlConfig(step_rule="down")


def test_stop_flag_ends_the_run_without_a_half_epoch(tmp_path: Path) -> None:
    stop = threading.Event()
    irl = _irl(tmp_path / "run", 5, stop=stop, on_epoch=lambda s: stop.set())
    result = irl.run()
    assert result.stopped and [h.epoch for h in result.history] == [1]
    state = json.loads((tmp_path / "run" / "epoch_0001" / "state.json").read_text())
    assert state["epoch"] == 1 and RunDirectory(tmp_path / "run").latest_epoch() == 1


def test_expert_std_scaling_learns_on_scaled_features_and_reports_original_units() -> None:
    demos = _cartpole_demos()
    fs = FeatureSet.from_names(CARTPOLE_NAMES, state_dim=4, env_id="CartPole-v1")
    irl = MaxEntIRL("CartPole-v1", fs, demos, seed=7,
                    irl=IrlConfig.from_task("CartPole-v1", epochs=1, feature_scaling="expert_std", **TINY_IRL),
                    learner=LearnerConfig.from_task("CartPole-v1", **TINY_PPO))
    states = demos.states
    spread = np.asarray(fs(states)).std(axis=0)
    # the loop's features have unit spread over the expert states; the constant stays 1
    np.testing.assert_allclose(np.asarray(irl.features(states))[:, :4].std(axis=0), 1.0)
    np.testing.assert_array_equal(np.asarray(irl.features(states))[:, 4], 1.0)
    first = irl.run().history[0]
    internal = irl.initial_theta()
    np.testing.assert_allclose(first.theta_before, internal / np.append(spread, 1.0))
    # reported weights on the unscaled features give the reward the learner was trained on
    raw = np.column_stack([np.asarray(fs(states)), np.ones(len(states))])
    np.testing.assert_allclose(raw @ np.array(first.theta_before), np.asarray(irl.features(states)) @ internal)
    # the step was taken on the scaled features: α·gap in their units
    np.testing.assert_allclose(np.array(first.theta) * np.append(spread, 1.0), internal + 0.2 * np.array(first.gap))
    with pytest.raises(InputError, match="feature_scaling"):
        IrlConfig(feature_scaling="minmax")


def test_zero_theta_init_trains_the_first_epoch_on_a_zero_reward() -> None:
    fs = FeatureSet.from_names(CARTPOLE_NAMES, state_dim=4, env_id="CartPole-v1")
    irl = MaxEntIRL("CartPole-v1", fs, _cartpole_demos(), seed=7,
                    irl=IrlConfig.from_task("CartPole-v1", epochs=1, theta_init="zero", **TINY_IRL),
                    learner=LearnerConfig.from_task("CartPole-v1", **TINY_PPO))
    first = irl.run().history[0]
    np.testing.assert_array_equal(first.theta_before, np.zeros(5))
    assert first.learned_return_mean == 0.0  # the learner saw reward 0 at every step
    np.testing.assert_allclose(first.theta, 0.2 * np.array(first.gap))  # the first step is α·(μ_e − μ_a)
    with pytest.raises(InputError, match="theta_init"):
        IrlConfig(theta_init="normal")


def test_feature_expectations_from_the_training_episodes_cost_no_extra_env_steps() -> None:
    """``mu_learner_from="training"``: env_steps are the learner's alone, and μ_learner comes from the same
    episodes whose true returns the epoch reports (CartPole pays 1 a step; the constant counts states)."""
    fs = FeatureSet.from_names(CARTPOLE_NAMES, state_dim=4, env_id="CartPole-v1")
    demos = _cartpole_demos()
    runs = {source: MaxEntIRL("CartPole-v1", fs, demos, seed=7,
                              irl=IrlConfig.from_task("CartPole-v1", epochs=2, mu_learner_from=source, **TINY_IRL),
                              learner=LearnerConfig.from_task("CartPole-v1", **TINY_PPO)).run().history
            for source in ("rollouts", "training")}
    assert [h.env_steps for h in runs["training"]] == [256, 512]
    assert runs["rollouts"][0].env_steps > 256  # + the 4 rollouts' steps
    mu_e_constant = float(np.mean(demos.lengths))
    for stats in runs["training"]:
        np.testing.assert_allclose(mu_e_constant - stats.gap[-1], stats.true_return_mean + 1.0)
    with pytest.raises(InputError, match="mu_learner_from"):
        IrlConfig(mu_learner_from="replay")
