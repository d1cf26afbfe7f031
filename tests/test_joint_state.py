"""Joint states read from real MuJoCo envs (gymnasium's v5 robots)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from feature4irl_ros.core.joint_state import JointStateError, joint_names, joint_positions_velocities


def test_hopper_joint_state_is_the_model_qpos_and_qvel() -> None:
    env = gym.make("Hopper-v5")
    obs, _ = env.reset(seed=3)
    for _ in range(5):
        obs, *_ = env.step(env.action_space.sample())
    assert joint_names(env) == ("rootx", "rootz", "rooty", "thigh_joint", "leg_joint", "foot_joint")
    positions, velocities = joint_positions_velocities(env)
    # gymnasium's Hopper observation is qpos[1:] followed by qvel (velocities clipped to ±10)
    np.testing.assert_allclose(obs[:5], positions[1:])
    np.testing.assert_allclose(obs[5:], np.clip(velocities, -10, 10))


def test_a_classic_control_env_has_no_joint_state() -> None:
    with pytest.raises(JointStateError, match="CartPole-v1 is not a MuJoCo env"):
        joint_names(gym.make("CartPole-v1"))


def test_a_free_root_joint_is_refused_by_name() -> None:
    with pytest.raises(JointStateError, match=r"joints \['root'\] are free or ball joints"):
        joint_names(gym.make("Ant-v5"))


def test_published_joints_are_empty_where_there_is_no_joint_state_to_publish() -> None:
    from feature4irl_ros.core.joint_state import published_joints

    assert published_joints(gym.make("CartPole-v1")) == () and published_joints(gym.make("Ant-v5")) == ()
    assert published_joints(gym.make("InvertedPendulum-v5")) == ("slider", "hinge")
