"""A feature set on a robot's joint-state layout, evaluated on the MuJoCo env's observation by name."""

from __future__ import annotations

import numpy as np
import pytest

from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.core.state_map import StateMapError, map_onto_observation, used_state_entries
from feature4irl_ros.core.tasks import task_settings

HOPPER_JOINTS = ("rootx", "rootz", "rooty", "thigh_joint", "leg_joint", "foot_joint")
JOINT_STATE_NAMES = tuple(f"{j}.position" for j in HOPPER_JOINTS) + tuple(f"{j}.velocity" for j in HOPPER_JOINTS)


def joint_state_features(names: list[str]) -> FeatureSet:
    return FeatureSet.from_names(names, state_dim=len(JOINT_STATE_NAMES), state_names=JOINT_STATE_NAMES)


def test_used_entries_are_the_ones_the_chosen_features_read() -> None:
    features = joint_state_features(["s3^2", "s1*s9", "1"])
    assert used_state_entries(features) == (1, 3, 9)


def test_joint_state_features_read_the_same_joints_from_the_hopper_observation() -> None:
    observation_names = task_settings("Hopper-v5")["state_names"]
    features = joint_state_features(["s3^2", "s1*s9", "s6"])  # thigh pos², rootz pos·thigh vel, rootx vel
    on_obs = map_onto_observation(features, observation_names, env_id="Hopper-v5")
    obs = np.random.default_rng(0).normal(size=(5, len(observation_names)))
    column = {name: obs[:, i] for i, name in enumerate(observation_names)}
    expected = np.stack([column["thigh_joint.position"] ** 2,
                         column["rootz.position"] * column["thigh_joint.velocity"],
                         column["rootx.velocity"]], axis=1)
    np.testing.assert_allclose(on_obs(obs), expected)
    assert on_obs.names == ("thigh_joint.position^2", "rootz.position*thigh_joint.velocity", "rootx.velocity")
    assert on_obs.state_dim == 11


def test_a_used_joint_the_observation_lacks_is_named_with_both_name_sets() -> None:
    observation_names = task_settings("Hopper-v5")["state_names"]
    features = joint_state_features(["s0^2"])  # rootx.position: gymnasium's Hopper leaves it out
    with pytest.raises(StateMapError) as error:
        map_onto_observation(features, observation_names, env_id="Hopper-v5")
    message = str(error.value)
    assert "['rootx.position']" in message and "thigh_joint.velocity" in message and "Hopper-v5" in message


def test_an_observation_of_the_wrong_size_is_refused() -> None:
    on_obs = map_onto_observation(joint_state_features(["s3"]), task_settings("Hopper-v5")["state_names"])
    with pytest.raises(StateMapError, match="11"):
        on_obs(np.zeros((2, 10)))


def test_joint_state_demonstrations_and_features_fit_the_hopper_observation() -> None:
    from feature4irl_ros.core.demos import Demonstrations, Episode
    from feature4irl_ros.core.state_map import fit_to_observation

    rng = np.random.default_rng(1)
    episodes = tuple(Episode(rng.normal(size=(6, len(JOINT_STATE_NAMES)))) for _ in range(3))
    demos = Demonstrations(episodes, JOINT_STATE_NAMES, "Hopper-v5")
    observation_names = task_settings("Hopper-v5")["state_names"]
    features, on_obs = fit_to_observation(joint_state_features(["s3^2", "s9"]), demos, "Hopper-v5",
                                          observation_names)
    assert on_obs.state_names == tuple(observation_names) and on_obs.state_dim == 11
    assert [e.length for e in on_obs] == [6, 6, 6]
    np.testing.assert_array_equal(on_obs.states[:, observation_names.index("thigh_joint.velocity")],
                                  demos.states[:, 9])
    # the reward features read the same numbers from either layout
    np.testing.assert_allclose(features(on_obs.states), joint_state_features(["s3^2", "s9"])(demos.states))


def test_features_already_on_the_observation_are_left_alone() -> None:
    from feature4irl_ros.core.demos import Demonstrations, Episode
    from feature4irl_ros.core.state_map import fit_to_observation

    features = FeatureSet.from_names(["s1^2"], state_dim=4)
    demos = Demonstrations((Episode(np.zeros((3, 4))),) * 3)
    assert fit_to_observation(features, demos, "CartPole-v1", task_settings("CartPole-v1")["state_names"]) == \
        (features, demos)


def test_demonstrations_missing_an_observation_joint_name_both_sets() -> None:
    from feature4irl_ros.core.demos import Demonstrations, Episode
    from feature4irl_ros.core.state_map import demonstrations_on_observation

    names = tuple(n for n in JOINT_STATE_NAMES if not n.startswith("foot_joint"))
    demos = Demonstrations((Episode(np.zeros((3, len(names)))),) * 3, names)
    with pytest.raises(StateMapError, match=r"\['foot_joint.position', 'foot_joint.velocity'\] are not in"):
        demonstrations_on_observation(demos, task_settings("Hopper-v5")["state_names"], env_id="Hopper-v5")


def test_restrict_to_entries_keeps_the_named_columns_in_order() -> None:
    from feature4irl_ros.core.demos import Demonstrations
    from feature4irl_ros.core.state_map import restrict_to_entries

    states = np.arange(12.0).reshape(4, 3)
    demos = Demonstrations.from_columns(states, np.array([0, 2, 4]), state_names=("a", "b", "c"))
    kept = restrict_to_entries(demos, ["c", "a"])
    assert kept.state_names == ("c", "a")
    np.testing.assert_array_equal(kept.states, states[:, [2, 0]])
    with pytest.raises(StateMapError, match=r"\['d'\] are not in the demonstrations' states \['a', 'b', 'c'\]"):
        restrict_to_entries(demos, ["a", "d"])


def test_features_on_the_observed_entries_take_those_columns_of_the_joint_state() -> None:
    from feature4irl_ros.core.demos import Demonstrations, Episode
    from feature4irl_ros.core.state_map import fit_to_observation

    observation_names = tuple(task_settings("Hopper-v5")["state_names"])
    rng = np.random.default_rng(2)
    demos = Demonstrations(tuple(Episode(rng.normal(size=(4, len(JOINT_STATE_NAMES)))) for _ in range(3)),
                           JOINT_STATE_NAMES, "Hopper-v5")
    features = FeatureSet.from_names(["s0^2"], state_dim=len(observation_names), state_names=observation_names)
    same, on_obs = fit_to_observation(features, demos, "Hopper-v5", observation_names)
    assert same is features and on_obs.state_names == observation_names
    np.testing.assert_array_equal(on_obs.states[:, 0], demos.states[:, JOINT_STATE_NAMES.index("rootz.position")])
