"""Simulator and expert nodes as real processes (console scripts) on this run's ROS domain."""

from __future__ import annotations

import re
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from helpers.processes import start_node as _start
from helpers.processes import stop as _stop
from helpers.processes import train_tiny_cartpole_policy

# one worker runs the whole module under pytest-xdist: its module-scoped fixtures are built once
pytestmark = pytest.mark.xdist_group("test_nodes_sim_expert")


# ----------------------------------------------------------------------------------------- helpers
def _number(log: Path, pattern: str) -> int:
    match = re.search(pattern, log.read_text())
    assert match, f"'{pattern}' not in {log}:\n{log.read_text()}"
    return int(match.group(1))


class _Graph:
    """A node of the test process: counts /sim/state and /sim/action and can drive the simulator."""

    def __init__(self, context: Any) -> None:
        import rclpy
        from feature4irl_msgs.msg import Action, EnvState
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile

        from feature4irl_ros.nodes.qos import ACTION_QOS, STATE_QOS

        self.node = rclpy.create_node("test_graph", context=context)
        self.states: list[Any] = []
        self.actions: list[Any] = []
        # A deep reader history: DDS keeps every message for this (slower) Python listener.
        deep = QoSProfile(depth=100_000, reliability=STATE_QOS.reliability, durability=STATE_QOS.durability)
        self.node.create_subscription(EnvState, "/sim/state", self.states.append, deep)
        self.node.create_subscription(Action, "/sim/action", self.actions.append, deep)
        self.action_pub = self.node.create_publisher(Action, "/sim/action", ACTION_QOS)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def spin_until(self, condition: Callable[[], bool], timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while not condition() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.05)
        return condition()

    def act(self, state: Any, value: float | list[float]) -> None:
        from feature4irl_msgs.msg import Action

        data = list(value) if isinstance(value, list) else [value]
        self.action_pub.publish(Action(episode=state.episode, step=state.step, data=data))

    def drive_until_exit(self, sim: subprocess.Popen[bytes], timeout: float) -> tuple[bool, set[tuple[int, int]]]:
        """Answers every new non-terminal state with action 1.0, like an expert, until ``sim`` exits.

        Returns whether it exited within ``timeout`` s and the (episode, step) keys answered."""
        answered: set[tuple[int, int]] = set()

        def drive() -> bool:
            for state in self.states:
                key = (state.episode, state.step)
                if key not in answered and not (state.terminated or state.truncated):
                    answered.add(key)
                    self.act(state, 1.0)
            return sim.poll() is not None

        return self.spin_until(drive, timeout), answered

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


@pytest.fixture(scope="module")
def cartpole_policy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real, barely trained PPO CartPole policy (episodes of about 10 steps)."""
    return train_tiny_cartpole_policy(tmp_path_factory.mktemp("policy") / "policy.zip")


class _ContinuousFourState(gym.Env[np.ndarray, np.ndarray]):
    """CartPole-sized observations with a Box action: a policy whose action space does not fit CartPole."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        return np.zeros(4, np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        return np.zeros(4, np.float32), 0.0, True, False, {}


@pytest.fixture(scope="module")
def box_action_policy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    path = tmp_path_factory.mktemp("policy") / "box_policy.zip"
    PPO("MlpPolicy", _ContinuousFourState(), n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu",
        policy_kwargs={"net_arch": [8]}).learn(64).save(path)
    return path


# ----------------------------------------------------------------------------------------- in-process
def test_fast_actor_gives_the_actions_of_predict() -> None:
    import torch
    from stable_baselines3 import PPO, SAC

    from feature4irl_ros.core.experts import ExpertPolicy
    from feature4irl_ros.core.numpy_policy import compile_actor

    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    for algo, env_id, kind in ((PPO, "CartPole-v1", "categorical"), (PPO, "Pendulum-v1", "gaussian"),
                               (SAC, "Pendulum-v1", "squashed")):
        policy = ExpertPolicy(algo("MlpPolicy", env_id, seed=1, device="cpu"))
        actor = compile_actor(policy, deterministic=True, seed=0)
        assert actor is not None and actor.kind == kind
        obs = rng.normal(scale=2.0, size=(300, policy.observation_space.shape[0]))
        expected = policy.act(obs, deterministic=True)
        got = actor.act(obs)
        assert got.shape == expected.shape
        if kind == "categorical":
            assert np.array_equal(got, expected)
            assert 0 < expected.mean() < 1  # both actions occur: the comparison means something
        else:
            np.testing.assert_allclose(got, expected, atol=1e-5)
        sampled = compile_actor(policy, deterministic=False, seed=0)
        again = compile_actor(policy, deterministic=False, seed=0)
        assert sampled is not None and again is not None
        first, second = sampled.act(obs), again.act(obs)
        assert np.array_equal(first, second)  # seeded
        assert not np.array_equal(first, got)  # and really sampled
        if kind != "categorical":
            space = policy.action_space
            assert np.all(first >= space.low) and np.all(first <= space.high)


def test_check_spaces(cartpole_policy: Path, box_action_policy: Path) -> None:
    from feature4irl_ros.core.experts import ExpertPolicy
    from feature4irl_ros.nodes.expert import ExpertError, check_spaces

    check_spaces(ExpertPolicy.load(cartpole_policy), "CartPole-v1", 4)
    with pytest.raises(ExpertError, match="states of size 3"):
        check_spaces(ExpertPolicy.load(cartpole_policy), "Pendulum-v1", 3)
    with pytest.raises(ExpertError, match=r"action space .* does not fit CartPole-v1"):
        check_spaces(ExpertPolicy.load(box_action_policy), "CartPole-v1", 4)


# ----------------------------------------------------------------------------------------- processes
@pytest.mark.slow
def test_lockstep_1000_steps_counts_agree_and_match_in_process_rollout(
        tmp_path: Path, cartpole_policy: Path, rclpy_context: Any) -> None:
    from rosbags.rosbag2 import Reader

    from feature4irl_ros.bags.reader import read_demonstrations
    from feature4irl_ros.core.experts import ExpertPolicy, rollout_demonstrations

    graph = _Graph(rclpy_context)
    bag, episodes, seed = tmp_path / "bag", 120, 7
    sim_log, expert_log = tmp_path / "simulator.log", tmp_path / "expert.log"
    # wait for the expert and this test's node: the whole run takes about a second, less than discovery may
    sim = _start("simulator", ["env_id:=CartPole-v1", f"seed:={seed}", "wait_for_subscribers:=2"], sim_log)
    expert = _start("expert", [f"policy:={cartpole_policy}", f"n_episodes:={episodes}", f"bag_path:={bag}"],
                    expert_log)
    try:
        graph.spin_until(lambda: expert.poll() is not None, 120)
        assert expert.wait(timeout=10) == 0, expert_log.read_text()
        graph.spin_until(lambda: False, 0.5)  # take what is still in flight to the test node
    finally:
        sim_rc = _stop(sim)
        _stop(expert)
        graph.close()
    assert sim_rc == 0, sim_log.read_text()

    sim_steps = _number(sim_log, r"simulated (\d+) steps")
    sent = _number(expert_log, r"sent (\d+) actions")
    demos = read_demonstrations(bag)
    steps = sum(ep.length - 1 for ep in demos)
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert len(demos) == episodes
    assert steps >= 1000, f"only {steps} steps: raise the number of episodes"
    # one action -> one step: simulator steps == actions the expert sent == actions and transitions recorded
    assert sim_steps == sent == steps
    assert _number(sim_log, r"(\d+) rejected actions") == 0, sim_log.read_text()
    assert counts == {"/sim/state": steps + episodes, "/sim/action": steps, "/demo/episode": episodes}
    # every recorded state crossed DDS to the test node too, each step exactly once in the bag
    seen = {(s.episode, s.step) for s in graph.states}
    recorded = [(ep.metadata["episode"], t) for ep in demos for t in range(ep.length)]
    assert len(set(recorded)) == len(recorded)
    assert set(recorded) <= seen
    # DDS lockstep loses nothing: the recording equals the same policy rolled out in-process
    reference = rollout_demonstrations(ExpertPolicy.load(cartpole_policy), "CartPole-v1", n_episodes=episodes,
                                       seed=seed, deterministic=True)
    for got, expected in zip(demos.episodes, reference.episodes, strict=True):
        assert got.metadata["reset_seed"] == expected.metadata["reset_seed"]
        np.testing.assert_array_equal(got.states, expected.states)
        np.testing.assert_array_equal(got.actions, expected.actions)
        np.testing.assert_array_equal(got.rewards, expected.rewards)


@pytest.mark.slow
def test_sigint_and_sigterm_finalise_and_exit_0(tmp_path: Path, cartpole_policy: Path, rclpy_context: Any) -> None:
    from feature4irl_ros.bags.reader import read_demonstrations

    graph = _Graph(rclpy_context)
    bag = tmp_path / "bag"
    sim_log, expert_log = tmp_path / "simulator.log", tmp_path / "expert.log"
    sim = _start("simulator", ["real_time_rate:=500.0"], sim_log)
    expert = _start("expert", [f"policy:={cartpole_policy}", "n_episodes:=100000", f"bag_path:={bag}",
                               "deterministic:=false", "seed:=1"], expert_log)
    try:
        # recording is under way once a few episodes went by on the graph
        assert graph.spin_until(lambda: sum(s.terminated or s.truncated for s in graph.states) >= 5, 120), \
            expert_log.read_text() + sim_log.read_text()
        expert_rc = _stop(expert, signal.SIGINT)
        sim_rc = _stop(sim, signal.SIGTERM)
    finally:
        _stop(expert)
        _stop(sim)
        graph.close()
    assert expert_rc == 0, expert_log.read_text()
    assert sim_rc == 0, sim_log.read_text()
    assert (bag / "metadata.yaml").is_file(), "bag not finalised"
    demos = read_demonstrations(bag)  # complete episodes only; the interrupted one is skipped
    assert len(demos) >= 4
    assert len(demos) == _number(expert_log, r"(\d+) complete episodes")
    assert "simulated" in sim_log.read_text()


@pytest.mark.slow
def test_bad_start_up_input_exits_nonzero_with_the_fix(tmp_path: Path, box_action_policy: Path,
                                                       cartpole_policy: Path) -> None:
    cases = {
        "unknown_env": ("simulator", ["env_id:=NoSuchEnv-v9"], r"NoSuchEnv-v9.*env_id:="),
        "negative_episodes": ("simulator", ["max_episodes:=-1"], r"max_episodes"),
        "wrong_type": ("simulator", ["real_time_rate:=fast"], r"real_time_rate.*real_time_rate:="),
        "no_policy": ("expert", [f"bag_path:={tmp_path / 'b1'}"], r"'policy' is required"),
        "no_bag_path": ("expert", [f"policy:={cartpole_policy}"], r"'bag_path' is required"),
        "existing_bag": ("expert", [f"policy:={cartpole_policy}", f"bag_path:={tmp_path}"], r"never overwritten"),
        "bad_sha": ("expert", [f"policy:={cartpole_policy}", f"bag_path:={tmp_path / 'b2'}", "policy_sha256:=ab"],
                    r"SHA-256"),
    }
    processes = {name: (_start(script, params, tmp_path / f"{name}.log"), pattern)
                 for name, (script, params, pattern) in cases.items()}
    for name, (process, pattern) in processes.items():
        try:
            rc = process.wait(timeout=120)
        finally:
            _stop(process)
        text = (tmp_path / f"{name}.log").read_text()
        assert rc == 2, f"{name}: rc {rc}\n{text}"
        assert re.search(pattern, text, re.S), f"{name}: no '{pattern}' in\n{text}"
    assert not (tmp_path / "b1").exists() and not (tmp_path / "b2").exists()


@pytest.mark.slow
def test_policy_with_wrong_action_space_leaves_no_bag(tmp_path: Path, box_action_policy: Path) -> None:
    bag = tmp_path / "bag"
    sim = _start("simulator", [], tmp_path / "simulator.log")
    expert = _start("expert", [f"policy:={box_action_policy}", f"bag_path:={bag}"], tmp_path / "expert.log")
    try:
        rc = expert.wait(timeout=120)
    finally:
        _stop(expert)
        assert _stop(sim) == 0
    text = (tmp_path / "expert.log").read_text()
    assert rc == 2, text
    assert "does not fit CartPole-v1" in text and "no bag was written" in text
    assert not bag.exists()


def test_parameters_set_at_run_time_are_validated(tmp_path: Path, rclpy_context: Any) -> None:
    from rclpy.parameter import Parameter, parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient

    graph = _Graph(rclpy_context)
    log = tmp_path / "simulator.log"
    sim = _start("simulator", ["seed:=4"], log)
    try:
        client = AsyncParameterClient(graph.node, "simulator")
        assert client.wait_for_services(timeout_sec=60), log.read_text()

        def set_one(name: str, value: Any) -> Any:
            future = client.set_parameters([Parameter(name, value=value)])
            assert graph.spin_until(future.done, 30)
            return future.result().results[0]

        rejected = set_one("max_episodes", -3)
        assert not rejected.successful and "max_episodes" in rejected.reason
        assert not set_one("republish_period_s", 0.0).successful
        assert not set_one("real_time_rate", "fast").successful  # wrong type
        assert not set_one("env_id", "Pendulum-v1").successful  # read-only: the env is built at start-up
        assert set_one("real_time_rate", 120.0).successful
        future = client.get_parameters(["real_time_rate", "max_episodes", "env_id"])
        assert graph.spin_until(future.done, 30)
        values = [parameter_value_to_python(v) for v in future.result().values]
        assert values == [120.0, 0, "CartPole-v1"]
        # still serving the lockstep after the rejected changes
        assert graph.spin_until(lambda: bool(graph.states), 30)
        assert sim.poll() is None
        graph.act(graph.states[-1], 1.0)
        assert graph.spin_until(lambda: any(s.step == 1 for s in graph.states), 30)
    finally:
        rc = _stop(sim)
        graph.close()
    assert rc == 0, log.read_text()


@pytest.mark.slow
def test_learned_reward_follows_feature_set_and_weights(tmp_path: Path, rclpy_context: Any) -> None:
    from feature4irl_msgs.msg import FeatureSet as FeatureSetMsg
    from feature4irl_msgs.msg import RewardWeights

    from feature4irl_ros.core.feature_set import FeatureSet
    from feature4irl_ros.msgs.conversions import feature_set_to_msg
    from feature4irl_ros.nodes.qos import LATCHED_QOS

    graph = _Graph(rclpy_context)
    log = tmp_path / "simulator.log"
    sim = _start("simulator", ["seed:=5"], log)
    try:
        assert graph.spin_until(lambda: bool(graph.states), 60), log.read_text()
        assert np.isnan(graph.states[-1].learned_reward) and graph.states[-1].feature_set_id == ""
        # latched: published before the simulator's subscriptions matched, still delivered
        fs_pub = graph.node.create_publisher(FeatureSetMsg, "/irl/feature_set", LATCHED_QOS)
        weights_pub = graph.node.create_publisher(RewardWeights, "/irl/reward_weights", LATCHED_QOS)
        wrong = FeatureSet.from_names(["s0", "s1^2"], state_dim=3)
        fs_pub.publish(feature_set_to_msg(wrong))
        assert graph.spin_until(lambda: "state size 3" in log.read_text(), 30), log.read_text()
        fs = FeatureSet.from_names(["s0", "s1^2", "s2*s3"], state_dim=4, env_id="CartPole-v1")
        theta = [0.5, -2.0, 3.0]
        fs_pub.publish(feature_set_to_msg(fs))
        weights_pub.publish(RewardWeights(feature_set_id=fs.id, env_id="CartPole-v1", feature_names=list(fs.names),
                                          weights=theta, epoch=1))
        assert graph.spin_until(lambda: "learned reward from epoch 1" in log.read_text(), 30), log.read_text()
        for _ in range(5):  # drive a few steps ourselves
            count = len(graph.states)
            graph.act(graph.states[-1], 0.0)
            assert graph.spin_until(lambda c=count: len(graph.states) > c, 30)
        state = graph.states[-1]
        assert state.feature_set_id == fs.id
        expected = float(fs(np.asarray(state.observation)[None, :])[0] @ np.asarray(theta))
        assert state.learned_reward == pytest.approx(expected, rel=1e-12)
        assert sim.poll() is None
    finally:
        rc = _stop(sim)
        graph.close()
    assert rc == 0, log.read_text()


@pytest.mark.slow
def test_learned_reward_follows_the_newest_weights_of_the_epochs_and_the_handed_on_reward(
        tmp_path: Path, rclpy_context: Any) -> None:
    from builtin_interfaces.msg import Time
    from feature4irl_msgs.msg import FeatureSet as FeatureSetMsg
    from feature4irl_msgs.msg import RewardWeights

    from feature4irl_ros.core.feature_set import FeatureSet
    from feature4irl_ros.msgs.conversions import feature_set_to_msg
    from feature4irl_ros.nodes.qos import LATCHED_QOS

    graph = _Graph(rclpy_context)
    fs = FeatureSet.from_names(["s0", "s1^2", "s2*s3"], state_dim=4, env_id="CartPole-v1")

    def weights(theta: list[float], epoch: int, stamp_s: int) -> Any:
        msg = RewardWeights(feature_set_id=fs.id, env_id="CartPole-v1", feature_names=list(fs.names),
                            weights=theta, epoch=epoch)
        msg.header.stamp = Time(sec=stamp_s)
        return msg

    # A late joiner: a finished run's three latched messages exist before the simulator starts, and the
    # handed-on reward is newer than the last epoch's weights, whatever order they arrive in.
    handed_on, last_epoch, next_run = [0.5, -2.0, 3.0], [9.0, 9.0, 9.0], [-1.0, 0.25, 0.0]
    graph.node.create_publisher(FeatureSetMsg, "/irl/feature_set", LATCHED_QOS).publish(feature_set_to_msg(fs))
    epoch_pub = graph.node.create_publisher(RewardWeights, "/irl/reward_weights", LATCHED_QOS)
    epoch_pub.publish(weights(last_epoch, 3, stamp_s=50))
    graph.node.create_publisher(RewardWeights, "/irl/learned_reward", LATCHED_QOS).publish(
        weights(handed_on, 2, stamp_s=100))
    log = tmp_path / "simulator.log"
    sim = _start("simulator", ["seed:=5"], log)

    def reward_after_a_step(theta: list[float]) -> None:
        count = len(graph.states)
        graph.act(graph.states[-1], 0.0)
        assert graph.spin_until(lambda: len(graph.states) > count, 30)
        state = graph.states[-1]
        expected = float(fs(np.asarray(state.observation)[None, :])[0] @ np.asarray(theta))
        assert state.learned_reward == pytest.approx(expected, rel=1e-12), log.read_text()

    try:
        assert graph.spin_until(lambda: bool(graph.states), 60), log.read_text()
        epoch_seen = ("ignored RewardWeights of epoch 3: older", "learned reward from epoch 3")
        assert graph.spin_until(lambda: "learned reward handed on epoch 2" in log.read_text()
                                and any(line in log.read_text() for line in epoch_seen), 30), log.read_text()
        reward_after_a_step(handed_on)
        epoch_pub.publish(weights(next_run, 1, stamp_s=200))  # a later run's first epoch replaces it
        assert graph.spin_until(lambda: "learned reward from epoch 1" in log.read_text(), 30), log.read_text()
        reward_after_a_step(next_run)
        # a newer one whose features do not match is ignored and does not hide an older valid one after it
        mismatched = weights([1.0, 2.0], 2, stamp_s=400)
        mismatched.feature_names = ["s0", "s1^2"]
        epoch_pub.publish(mismatched)
        assert graph.spin_until(lambda: "ignored RewardWeights of epoch 2: features" in log.read_text(), 30), \
            log.read_text()
        reward_after_a_step(next_run)
        late_valid = [2.0, 0.5, -1.0]
        epoch_pub.publish(weights(late_valid, 4, stamp_s=300))
        assert graph.spin_until(lambda: "learned reward from epoch 4" in log.read_text(), 30), log.read_text()
        reward_after_a_step(late_valid)
    finally:
        rc = _stop(sim)
        graph.close()
    assert rc == 0, log.read_text()


# (env, state size, state features, action feature names as the irl node writes them, action sent)
ACTION_FEATURE_CASES = [
    ("Pendulum-v1", 3, ["s0", "s2^2"], ["a0^2"], [1.5]),
    # a MuJoCo robot: the a_j² features carry the joint each actuator drives (core/joint_state.actuated_joints)
    ("Reacher-v5", 10, ["s0", "s8^2"], ["joint0.effort^2", "joint1.effort^2"], [0.5, -0.25]),
]


@pytest.mark.slow
@pytest.mark.parametrize(("env_id", "state_dim", "state_features", "action_names", "action"), ACTION_FEATURE_CASES,
                         ids=[case[0] for case in ACTION_FEATURE_CASES])
def test_learned_reward_charges_the_action_when_the_weights_have_action_features(
        tmp_path: Path, rclpy_context: Any, env_id: str, state_dim: int, state_features: list[str],
        action_names: list[str], action: list[float]) -> None:
    from feature4irl_msgs.msg import FeatureSet as FeatureSetMsg
    from feature4irl_msgs.msg import RewardWeights

    from feature4irl_ros.core.feature_set import FeatureSet
    from feature4irl_ros.msgs.conversions import feature_set_to_msg
    from feature4irl_ros.nodes.qos import LATCHED_QOS

    graph = _Graph(rclpy_context)
    log = tmp_path / "simulator.log"
    sim = _start("simulator", ["seed:=5", f"env_id:={env_id}"], log)
    try:
        assert graph.spin_until(lambda: bool(graph.states), 60), log.read_text()
        fs = FeatureSet.from_names(state_features, state_dim=state_dim, env_id=env_id)
        state_theta, action_theta, constant = [0.5, -0.1], [-0.7, -0.3][:len(action)], 0.25
        graph.node.create_publisher(FeatureSetMsg, "/irl/feature_set", LATCHED_QOS).publish(feature_set_to_msg(fs))
        graph.node.create_publisher(RewardWeights, "/irl/reward_weights", LATCHED_QOS).publish(
            RewardWeights(feature_set_id=fs.id, env_id=env_id, feature_names=[*fs.names, *action_names, "1"],
                          weights=[*state_theta, *action_theta, constant], epoch=2))
        assert graph.spin_until(lambda: "learned reward from epoch 2" in log.read_text(), 30), log.read_text()
        count = len(graph.states)
        graph.act(graph.states[-1], action)
        assert graph.spin_until(lambda: len(graph.states) > count, 30)
        state = graph.states[-1]
        s = np.asarray(state.observation)
        assert list(state.action) == action
        expected = (float(fs(s[None, :])[0] @ np.asarray(state_theta))
                    + sum(w * a ** 2 for w, a in zip(action_theta, action, strict=True)) + constant)
        assert state.learned_reward == pytest.approx(expected, rel=1e-12)
    finally:
        rc = _stop(sim)
        graph.close()
    assert rc == 0, log.read_text()


def test_vecnormalize_statistics_are_applied_when_acting(tmp_path: Path, cartpole_policy: Path) -> None:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    from feature4irl_ros.core.experts import ExpertPolicy
    from feature4irl_ros.core.numpy_policy import compile_actor
    from feature4irl_ros.nodes.expert import ExpertError, load_policy

    venv = VecNormalize(make_vec_env("CartPole-v1", n_envs=2, seed=0))
    venv.reset()
    for _ in range(50):
        venv.step(np.array([0, 1]))
    stats = tmp_path / "vecnormalize.pkl"
    venv.save(str(stats))
    policy = load_policy(str(cartpole_policy), algo="ppo", sha256="", vecnormalize=str(stats))
    np.testing.assert_array_equal(policy.obs_rms.mean, venv.obs_rms.mean)
    obs = np.random.default_rng(0).normal(size=(200, 4))
    actor = compile_actor(policy, deterministic=True, seed=0)
    assert actor is not None
    normalized = policy.act(obs, deterministic=True)
    assert np.array_equal(actor.act(obs), normalized)
    # acting = the plain policy on (obs - mean) / sqrt(var + eps), clipped; and that differs from raw obs
    assert not np.array_equal(ExpertPolicy.load(cartpole_policy).act(obs, deterministic=True), normalized)
    raw = ExpertPolicy.load(cartpole_policy).act(np.clip((obs - venv.obs_rms.mean) / np.sqrt(venv.obs_rms.var + 1e-8),
                                                         -10, 10), deterministic=True)
    assert np.array_equal(normalized, raw)
    bad = tmp_path / "bad.pkl"
    bad.write_bytes(__import__("pickle").dumps([1, 2, 3]))
    with pytest.raises(ExpertError, match="VecNormalize"):
        load_policy(str(cartpole_policy), algo="ppo", sha256="", vecnormalize=str(bad))
    # statistics of the wrong size or with NaN are refused like a bad obs_rms.json, naming the file
    for name, mean in (("wrong_size.pkl", [0.0] * 3), ("nan.pkl", [0.0, float("nan"), 0.0, 0.0])):
        broken = tmp_path / name
        broken.write_bytes(__import__("pickle").dumps({"mean": mean, "var": [1.0] * len(mean)}))
        with pytest.raises(ExpertError, match=rf"{name}.*shape \(4,\)"):
            load_policy(str(cartpole_policy), algo="ppo", sha256="", vecnormalize=str(broken))
    with pytest.raises(ExpertError, match=r"missing\.pkl' not found"):
        load_policy(str(cartpole_policy), algo="ppo", sha256="", vecnormalize=str(tmp_path / "missing.pkl"))


def test_simulator_exits_0_after_max_episodes(tmp_path: Path, rclpy_context: Any) -> None:
    graph = _Graph(rclpy_context)
    log = tmp_path / "simulator.log"
    sim = _start("simulator", ["max_episodes:=2", "seed:=9"], log)
    try:
        exited, answered = graph.drive_until_exit(sim, 60)
        assert exited, log.read_text()
        graph.spin_until(lambda: False, 0.3)
    finally:
        rc = _stop(sim)
        graph.close()
    assert rc == 0, log.read_text()
    ends = [s for s in graph.states if s.terminated or s.truncated]
    assert [(s.episode, s.reset_seed) for s in ends] == [(0, 9), (1, 10)]
    assert _number(log, r"simulated (\d+) steps") == sum(s.step for s in ends) == len(answered)


def test_real_time_rate_spaces_the_steps(tmp_path: Path, rclpy_context: Any) -> None:
    rate = 40.0
    graph = _Graph(rclpy_context)
    log = tmp_path / "simulator.log"
    sim = _start("simulator", ["max_episodes:=2", "seed:=9", f"real_time_rate:={rate}"], log)
    try:  # answered at once: without pacing a step would follow within milliseconds
        assert graph.drive_until_exit(sim, 60)[0], log.read_text()
    finally:
        rc = _stop(sim)
        graph.close()
    assert rc == 0, log.read_text()
    stamp = {(s.episode, s.step): s.header.stamp.sec + 1e-9 * s.header.stamp.nanosec for s in graph.states}
    gaps = [stamp[(e, t)] - stamp[(e, t - 1)] for (e, t) in stamp if t >= 2 and (e, t - 1) in stamp]
    assert len(gaps) >= 10, sorted(stamp)
    assert min(gaps) >= 0.9 / rate, gaps  # never faster than the rate (10 % for timer and stamp jitter)
    assert float(np.median(gaps)) <= 3.0 / rate, gaps  # and paced, not stalled


def test_simulator_holds_its_first_state_until_enough_subscribers(tmp_path: Path, rclpy_context: Any) -> None:
    import rclpy
    from feature4irl_msgs.msg import EnvState
    from rclpy.executors import SingleThreadedExecutor

    from feature4irl_ros.nodes.qos import STATE_QOS

    # a topic of its own (remapped), so subscriptions other tests' nodes leave behind are not counted
    topic = "/hold_test/sim/state"
    node = rclpy.create_node("hold_test", context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    states: list[Any] = []
    node.create_subscription(EnvState, topic, states.append, STATE_QOS)

    def spin_until(condition: Callable[[], bool], timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while not condition() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        return condition()

    log = tmp_path / "simulator.log"
    sim = _start("simulator", ["wait_for_subscribers:=2", "republish_period_s:=0.05"], log,
                 remaps=[f"/sim/state:={topic}"])
    try:
        # one subscriber: the simulator is up and matched, but sends nothing
        assert spin_until(lambda: node.count_publishers(topic) >= 1, 60), log.read_text()
        spin_until(lambda: False, 1.5)
        assert states == [], "a state was sent before the second subscriber"
        node.create_subscription(EnvState, topic, lambda _msg: None, STATE_QOS)
        assert spin_until(lambda: len(states) >= 1, 30), log.read_text()
        assert (states[0].episode, states[0].step) == (0, 0)
    finally:
        rc = _stop(sim)
        executor.shutdown()
        node.destroy_node()
    assert rc == 0, log.read_text()
    assert f"2 subscriptions of {topic} matched: starting" in log.read_text()
