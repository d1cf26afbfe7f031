"""SB3 settings from JSON and the progress line of long trainings (real PPO at a tiny budget)."""

from __future__ import annotations

import io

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
    assert lines[-1].startswith("[probe] finished: 128/128 steps") and "mean return of the last" in lines[-1]
