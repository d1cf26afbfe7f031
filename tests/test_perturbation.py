"""Changed dynamics on real gymnasium envs: attributes, derived attributes, MuJoCo model fields, errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from feature4irl_ros.core.perturbation import Condition, PerturbationError, apply_perturbations, parse_perturbations
from feature4irl_ros.core.tasks import make_perturbed_env


def test_parse_gives_floats_and_names_bad_items() -> None:
    assert parse_perturbations(["m=1.3", "model.body_mass[thigh]=4"]) == {"m": 1.3, "model.body_mass[thigh]": 4.0}
    for item, message in [("m", "not KEY=VALUE"), ("m=heavy", "'heavy' is not a number"), ("m=nan", "finite")]:
        with pytest.raises(PerturbationError, match=message):
            parse_perturbations([item])
    with pytest.raises(PerturbationError, match="given twice"):
        parse_perturbations(["m=1", "m=2"])


def test_pendulum_mass_changes_the_swing() -> None:
    nominal, heavy = gym.make("Pendulum-v1"), make_perturbed_env("Pendulum-v1", {"m": 2.0})
    assert heavy.unwrapped.m == 2.0
    for env in (nominal, heavy):
        env.reset(seed=1)
    a, *_ = nominal.step(np.array([2.0], dtype=np.float32))
    b, *_ = heavy.step(np.array([2.0], dtype=np.float32))
    assert not np.allclose(a, b)


def test_cartpole_length_recomputes_what_the_constructor_derived() -> None:
    env = make_perturbed_env("CartPole-v1", {"length": 0.75, "masspole": 0.2})
    assert env.unwrapped.polemass_length == pytest.approx(0.2 * 0.75)
    assert env.unwrapped.total_mass == pytest.approx(0.2 + 1.0)


def test_a_class_attribute_key_nobody_listed_works_per_instance() -> None:
    env = make_perturbed_env("Acrobot-v1", {"LINK_MASS_2": 1.5})
    assert env.unwrapped.LINK_MASS_2 == 1.5
    assert gym.make("Acrobot-v1").unwrapped.LINK_MASS_2 == 1.0  # the class is untouched


def test_an_unknown_key_lists_the_valid_ones() -> None:
    with pytest.raises(PerturbationError, match=r"unknown perturbation key 'mass'.*\bm\b.*max_torque"):
        make_perturbed_env("Pendulum-v1", {"mass": 2.0})


def test_a_value_that_breaks_the_env_is_refused() -> None:
    with pytest.raises(PerturbationError, match="length=0 breaks the env"):
        make_perturbed_env("CartPole-v1", {"length": 0.0})


def test_mujoco_body_mass_by_name() -> None:
    env = gym.make("Hopper-v5")
    changed = apply_perturbations(env, {"model.body_mass[thigh]": 6.0, "model.geom_friction[foot_geom][0]": 0.5})
    model = env.unwrapped.model
    assert model.body_mass[2] == 6.0 and changed["model.body_mass[thigh]"][1] == 6.0
    assert model.geom_friction[-1][0] == 0.5
    with pytest.raises(PerturbationError, match=r"'shin' is not a body of the model: choose from \['world', 'torso'"):
        apply_perturbations(gym.make("Hopper-v5"), {"model.body_mass[shin]": 1.0})
    with pytest.raises(PerturbationError, match="has 3 columns"):
        apply_perturbations(gym.make("Hopper-v5"), {"model.geom_friction[foot_geom]": 1.0})


def _start_spread(env: gym.Env, resets: int = 200) -> float:
    return float(np.mean(np.std([env.reset(seed=i)[0] for i in range(resets)], axis=0)))


@pytest.mark.parametrize("env_id", ["CartPole-v1", "Pendulum-v1", "Hopper-v5"])
def test_reset_noise_widens_the_start_states(env_id: str) -> None:
    nominal, wide = _start_spread(make_perturbed_env(env_id, {})), _start_spread(make_perturbed_env(env_id, {}, 3.0))
    assert wide > 1.5 * nominal


def test_reset_noise_and_dynamics_compose_and_name_the_condition() -> None:
    env = make_perturbed_env("CartPole-v1", {"length": 0.75}, 2.0)
    assert env.unwrapped.length == 0.75
    assert np.max(np.abs([env.reset(seed=i)[0] for i in range(100)])) > 0.05  # nominal bounds are ±0.05
    assert Condition({"length": 0.75, "force_mag": 5}, 2.0).name == "force_mag=5,length=0.75,reset_noise=2"
    assert Condition().name == "nominal"
    assert Condition.from_dict(Condition({"m": 1.3}).to_dict()) == Condition({"m": 1.3})


def test_reset_noise_needs_a_positive_factor_and_a_known_reset() -> None:
    with pytest.raises(PerturbationError, match="positive factor"):
        make_perturbed_env("CartPole-v1", {}, 0.0)
    with pytest.raises(PerturbationError, match=r"MountainCar-v0 has no reset_noise_scale.*reset_options"):
        make_perturbed_env("MountainCar-v0", {}, 2.0)
