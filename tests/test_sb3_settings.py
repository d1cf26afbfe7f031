"""SB3 settings from JSON and the progress line of long trainings (real PPO at a tiny budget)."""

from __future__ import annotations

import io

import numpy as np
import pytest
from stable_baselines3 import PPO
from torch import nn

from feature4irl_ros.core.sb3_settings import ProgressLine, policy_kwargs_from_json
from feature4irl_ros.errors import InputError


def test_activation_names_become_torch_classes() -> None:
    kwargs = policy_kwargs_from_json({"activation_fn": "relu", "net_arch": {"pi": [8], "vf": [8]}, "ortho_init": False})
    assert kwargs == {"activation_fn": nn.ReLU, "net_arch": {"pi": [8], "vf": [8]}, "ortho_init": False}


def test_an_unknown_activation_names_the_valid_ones() -> None:
    with pytest.raises(InputError, match="relu, tanh"):
        policy_kwargs_from_json({"activation_fn": "sigmoid"})


def test_progress_line_reports_steps_speed_and_returns() -> None:
    stream = io.StringIO()
    model = PPO("MlpPolicy", "CartPole-v1", n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu",
                policy_kwargs={"net_arch": [8]})
    model.learn(total_timesteps=128, callback=ProgressLine("probe", 128, every_s=0.0, stream=stream))
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("[probe] started: 0/128 steps")
    assert any(line.startswith("[probe] training: ") for line in lines)
    assert lines[-1].startswith("[probe] finished: 128/128 steps") and "mean true return of the last" in lines[-1]


def _final_mean_return(stream: io.StringIO) -> float:
    last = stream.getvalue().splitlines()[-1]
    assert "mean true return of the last" in last, last
    return float(last.rsplit(" ", 1)[-1])


def test_progress_line_reports_the_true_return_of_a_learned_reward_learner() -> None:
    from feature4irl_ros.core.feature_set import FeatureSet
    from feature4irl_ros.core.learners import make_reward_venv

    # the learned reward -s2² is <= 0 on every step; CartPole's true reward is +1 a step
    features = FeatureSet.from_names(["s2^2"], state_dim=4, env_id="CartPole-v1")
    venv = make_reward_venv("CartPole-v1", features, np.array([-1.0]), n_envs=2, normalize_reward=False)
    seen: list[float] = []
    original = venv.step_wait

    def step_wait():  # type: ignore[no-untyped-def]
        obs, rewards, dones, infos = original()
        seen.extend(info["true_episode_return"] for info in infos if "true_episode_return" in info)
        return obs, rewards, dones, infos

    venv.step_wait = step_wait  # type: ignore[method-assign]
    stream = io.StringIO()
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu",
                policy_kwargs={"net_arch": [8]})
    model.learn(total_timesteps=256, callback=ProgressLine("irl", 256, every_s=0.0, stream=stream))
    assert len(seen) >= 3
    assert _final_mean_return(stream) == pytest.approx(round(float(np.mean(seen[-100:])), 1), abs=0.051)


def test_progress_line_reports_returns_of_an_env_without_a_monitor() -> None:
    from feature4irl_ros.core.learners import make_true_reward_venv

    stream = io.StringIO()
    model = PPO("MlpPolicy", make_true_reward_venv("CartPole-v1", n_envs=2), n_steps=64, batch_size=64, n_epochs=1,
                seed=0, device="cpu", policy_kwargs={"net_arch": [8]})
    model.learn(total_timesteps=256, callback=ProgressLine("ceiling", 256, every_s=0.0, stream=stream))
    assert not model.ep_info_buffer  # no Monitor: SB3 itself saw no episodes
    assert 8.0 <= _final_mean_return(stream) <= 200.0  # CartPole's +1 a step, not 0 and not a learned sum
