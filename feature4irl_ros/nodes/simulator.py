"""Simulator node: one gymnasium environment stepped in lockstep with ``sim/action``.

Publishes ``sim/state`` (EnvState) after every reset and every step; each Action whose
(episode, step) names the current state advances the environment by exactly one step; a repeated
answer to an already applied state is ignored, any other Action is rejected with a warning (stale),
so no step is dropped or repeated. Episode
``i`` is reset with seed ``seed + i``, the convention of ``core.experts.rollout_demonstrations``, so a
deterministic policy driven over DDS reproduces the in-process rollout exactly. At each episode end
an EpisodeSummary goes to ``demo/episode``.

Start-up handshake: a VOLATILE state published before a subscriber has matched is lost, so while no
Action has answered the current state for ``republish_period_s`` the simulator publishes it again
(subscribers dedupe by (episode, step)). The same rule recovers from a driver that restarts.

MuJoCo envs: beside every EnvState, ``joint_states`` (``sensor_msgs/JointState``: the model's joint
names, positions, velocities) with the same stamp, so each demonstration exists as a plain robot bag too.

Learned reward: the latest ``irl/feature_set`` and RewardWeights (all latched) give
``learned_reward = theta . phi(s)`` in every EnvState (NaN until both are known and agree). The
RewardWeights is the newest by header stamp of ``irl/reward_weights`` (each epoch's θ) and
``irl/learned_reward`` (the reward a finished run hands on; it wins a tie), so a late joiner that gets
both latched messages in either order follows the handed-on reward, and a later run's epochs replace it.
One whose features do not match the FeatureSet is ignored and does not count as newest.
"""

from __future__ import annotations

import math
import time
from array import array
from typing import Any

import gymnasium as gym
import numpy as np
from feature4irl_msgs.msg import Action, EnvState, EpisodeSummary, RewardWeights
from feature4irl_msgs.msg import FeatureSet as FeatureSetMsg
from numpy.typing import NDArray
from sensor_msgs.msg import JointState

from feature4irl_ros.core.joint_state import actuated_joints, joint_positions_velocities, published_joints
from feature4irl_ros.core.tasks import make_env
from feature4irl_ros.errors import InputError
from feature4irl_ros.nodes.params import EXECUTOR_PARAM, ParamSpec, declare_validated
from feature4irl_ros.nodes.qos import (
    ACTION_QOS,
    ACTION_TOPIC,
    EPISODE_QOS,
    EPISODE_TOPIC,
    FEATURE_SET_TOPIC,
    JOINT_STATES_QOS,
    JOINT_STATES_TOPIC,
    LATCHED_QOS,
    LEARNED_REWARD_TOPIC,
    REWARD_WEIGHTS_TOPIC,
    STATE_QOS,
    STATE_TOPIC,
)
from feature4irl_ros.nodes.runner import JobNode, run_node


class SimulatorError(InputError):
    """The simulator cannot run this task (unknown id, unsupported spaces); the message names the fix."""


def _nonempty(value: Any) -> str | None:
    return "must not be empty: name a gymnasium id, e.g. -p env_id:=CartPole-v1" if not str(value).strip() else None


PARAMS = (
    ParamSpec("env_id", "CartPole-v1", "gymnasium id of the task (its observation space must be a Box)",
              validator=_nonempty),
    ParamSpec("seed", 0, "episode i is reset with seed + i", minimum=0),
    ParamSpec("max_episodes", 0, "exit 0 after this many finished episodes (0 = unlimited)", minimum=0),
    ParamSpec("stamp_clock", "ros", "header stamps: 'ros' = the node clock (wall time, or /clock with "
              "use_sim_time); 'simulated' = 0 at start, one env time step per step and per reset (bags "
              "recorded with it are reproducible byte for byte)", choices=("ros", "simulated")),
    ParamSpec("real_time_rate", 0.0, "at most this many steps per second, for watching (0 = as fast as the "
              "lockstep allows)", minimum=0.0),
    ParamSpec("wait_for_subscribers", 0, "send the first state only once this many subscriptions of sim/state "
              "are matched (e.g. 2: the expert and a monitor that must see every state); 0 = do not wait",
              minimum=0),
    ParamSpec("republish_period_s", 0.25, "re-send the current state when no action answered it for this long "
              "(start-up handshake)", minimum=0.01, maximum=60.0),
    EXECUTOR_PARAM,
)


def env_time_step_s(env: gym.Env) -> float:
    """Simulated seconds per step: the task's ``dt`` (or CartPole's ``tau``), else 1 / render_fps, else 0.01."""
    unwrapped = env.unwrapped
    for name in ("dt", "tau"):
        value = getattr(unwrapped, name, None)
        if isinstance(value, (int, float)) and value > 0:
            return float(value)
    fps = (env.metadata or {}).get("render_fps")
    return 1.0 / float(fps) if isinstance(fps, (int, float)) and fps > 0 else 0.01


class SimulatorNode(JobNode):
    """Steps ``env_id`` once per matching Action; see the module docstring for the protocol."""

    def __init__(self) -> None:
        super().__init__("simulator")
        self.params = declare_validated(self, PARAMS, read_only=("env_id", "seed", "stamp_clock", "executor"))
        self.executor_kind = self.params["executor"]
        self.env_id: str = self.params["env_id"]
        self.env = _make_env(self.env_id)
        space = self.env.observation_space
        self.state_dim = int(np.prod(space.shape))  # type: ignore[arg-type]
        self.step_ns = round(env_time_step_s(self.env) * 1e9)
        self._simulated_clock = self.params["stamp_clock"] == "simulated"
        self.state_pub = self.create_publisher(EnvState, STATE_TOPIC, STATE_QOS)
        self.episode_pub = self.create_publisher(EpisodeSummary, EPISODE_TOPIC, EPISODE_QOS)
        self.joints = published_joints(self.env)  # () unless a MuJoCo env: EnvState only
        self.joint_pub = self.create_publisher(JointState, JOINT_STATES_TOPIC, JOINT_STATES_QOS) \
            if self.joints else None
        self._last_joint_state: JointState | None = None
        self.create_subscription(Action, ACTION_TOPIC, self.on_action, ACTION_QOS)
        self.create_subscription(FeatureSetMsg, FEATURE_SET_TOPIC, self.on_feature_set, LATCHED_QOS)
        self.create_subscription(RewardWeights, REWARD_WEIGHTS_TOPIC, self.on_reward_weights, LATCHED_QOS)
        self.create_subscription(RewardWeights, LEARNED_REWARD_TOPIC, self.on_learned_reward, LATCHED_QOS)
        self.create_timer(0.05, self._on_timer)

        self.feature_set: Any = None
        self._reward_features: Any = None  # the FeatureSet, or it plus the constant "1"
        self._feature_set_id = ""
        self._theta: NDArray[np.float64] | None = None
        self._pending_weights: tuple[RewardWeights, bool] | None = None  # (message, handed on)
        self._newest_weights: tuple[int, bool] | None = None  # (stamp ns, handed on) of the newest one taken
        self._applied_weights: tuple[int, bool] | None = None  # the same of the last one applied

        self.episode = 0
        self.step = 0
        self.total_steps = 0
        self.finished_episodes = 0
        self.rejected_actions = 0
        self.duplicate_actions = 0
        self._last_applied: tuple[int, int] | None = None
        self.done = False
        self._waiting_for = int(self.params["wait_for_subscribers"])
        self._reset()
        self.get_logger().info(
            f"simulating {self.env_id} (state size {self.state_dim}, actions {self.env.action_space}); "
            f"seed {self.params['seed']}, max_episodes {self.params['max_episodes'] or 'unlimited'}")

    # ------------------------------------------------------------------ lockstep
    def _reset(self) -> None:
        self.reset_seed = int(self.params["seed"]) + self.episode
        obs, _ = self.env.reset(seed=self.reset_seed)
        self.env.action_space.seed(self.reset_seed)
        self.step = 0
        self.true_return = 0.0
        self.learned_return = 0.0
        self._publish(obs, (), 0.0, False, False)

    def _publish(self, obs: Any, action: Any, reward: float, terminated: bool, truncated: bool) -> None:
        observation = np.asarray(obs, dtype=np.float64).ravel()
        learned = self._learned_reward(observation, action)
        if self.step > 0:
            self.learned_return += learned
        state = EnvState(env_id=self.env_id, episode=self.episode, step=self.step,
                         observation=array("d", observation.tobytes()), action=array("d", action),
                         reward=float(reward), learned_reward=learned, reset_seed=self.reset_seed,
                         feature_set_id=self._feature_set_id if self._theta is not None else "",
                         terminated=terminated, truncated=truncated)
        state.header.stamp.sec, state.header.stamp.nanosec = divmod(self._stamp_ns(), 1_000_000_000)
        self._last_state = state
        if self.joint_pub is not None:
            positions, velocities = joint_positions_velocities(self.env)
            joint_state = JointState(name=list(self.joints), position=positions.tolist(),
                                     velocity=velocities.tolist())
            joint_state.header.stamp = state.header.stamp
            self._last_joint_state = joint_state
        self._published_at = time.monotonic()
        if not self._waiting_for:  # before the start, the timer sends the held first state
            self._send_state()

    def _send_state(self) -> None:
        """The current EnvState, preceded by its JointState (MuJoCo envs)."""
        if self.joint_pub is not None and self._last_joint_state is not None:
            self.joint_pub.publish(self._last_joint_state)
        self.state_pub.publish(self._last_state)

    def on_action(self, msg: Action) -> None:
        """Applies the Action if it answers the current state; one action, one step."""
        if self._waiting_for:  # no state was sent yet, so nothing can be answered
            return
        if self.done:
            self._reject(msg, "max_episodes reached; the simulator is shutting down")
            return
        if (msg.episode, msg.step) == self._last_applied:
            # The answer to a re-sent state (start-up handshake): already applied, nothing to do.
            self.duplicate_actions += 1
            return
        if msg.episode != self.episode or msg.step != self.step:
            self._reject(msg, f"the current state is episode {self.episode} step {self.step}: an Action must "
                         f"answer the latest {self.state_pub.topic_name}")
            return
        try:
            action, recorded = self._to_env_action(msg.data)
        except ValueError as error:
            self._reject(msg, str(error))
            return
        self._throttle()
        self._last_applied = (self.episode, self.step)
        obs, reward, terminated, truncated, _ = self.env.step(action)
        self.step += 1
        self.total_steps += 1
        self.true_return += float(reward)
        self._publish(obs, recorded, float(reward), bool(terminated), bool(truncated))
        if terminated or truncated:
            self._end_episode(bool(terminated), bool(truncated))

    def _stamp_ns(self) -> int:
        """Header stamp of the current state: the node clock, or simulated time (steps + resets) × dt."""
        if self._simulated_clock:
            return (self.total_steps + self.episode) * self.step_ns
        return int(self.get_clock().now().nanoseconds)

    def _reject(self, msg: Action, why: str) -> None:
        self.rejected_actions += 1
        self.get_logger().warning(f"rejected action for episode {msg.episode} step {msg.step}: {why}",
                                  throttle_duration_sec=1.0)

    def _to_env_action(self, data: Any) -> tuple[Any, list[float]]:
        """Action message data -> (value for env.step, floats recorded in EnvState.action)."""
        space = self.env.action_space
        if isinstance(space, gym.spaces.Discrete):
            if len(data) != 1 or not float(data[0]).is_integer():
                raise InputError(f"{self.env_id} has a Discrete action space: send one integer-valued float, "
                                 f"got {list(data)}")
            index = int(data[0])
            if not int(space.start) <= index < int(space.start) + int(space.n):
                raise InputError(f"action {index} is outside {space}")
            return index, [float(index)]
        assert isinstance(space, gym.spaces.Box)
        values = np.asarray(data, dtype=np.float64)
        if values.size != int(np.prod(space.shape)) or not np.all(np.isfinite(values)):
            raise InputError(f"{self.env_id} expects {int(np.prod(space.shape))} finite action values, "
                             f"got {values.tolist()}")
        return values.reshape(space.shape).astype(space.dtype), values.tolist()

    def _throttle(self) -> None:
        rate = float(self.params["real_time_rate"])
        # From the last publish (its stamp), not from a schedule: a late step never makes the next one early.
        delay = self._published_at + 1.0 / rate - time.monotonic() if rate > 0 else 0.0
        if delay > 0:
            time.sleep(delay)

    def _end_episode(self, terminated: bool, truncated: bool) -> None:
        summary = EpisodeSummary()
        stamp = self._stamp_ns()
        summary.header.stamp.sec, summary.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        summary.env_id = self.env_id
        summary.episode = self.episode
        summary.length = self.step
        summary.true_return = self.true_return
        summary.learned_return = self.learned_return
        summary.reset_seed = self.reset_seed
        summary.terminated = terminated
        summary.truncated = truncated
        self.episode_pub.publish(summary)
        self.finished_episodes += 1
        limit = int(self.params["max_episodes"])
        if limit and self.finished_episodes >= limit:
            self.done = True
            self.get_logger().info(f"max_episodes={limit} reached")
            self.finish()
            return
        self.episode += 1
        self._reset()

    def _on_timer(self) -> None:
        # Handshake: the current state waited republish_period_s without an answer -> send it again.
        if self.done or self.state_pub.get_subscription_count() == 0:
            return
        if self._waiting_for:
            if self.state_pub.get_subscription_count() < self._waiting_for:
                return
            topic = self.state_pub.topic_name
            self.get_logger().info(f"{self._waiting_for} subscriptions of {topic} matched: starting")
            self._waiting_for = 0
            self._send_state()
            self._published_at = time.monotonic()
            return
        if time.monotonic() - self._published_at >= float(self.params["republish_period_s"]):
            self._send_state()
            self._published_at = time.monotonic()

    # ------------------------------------------------------------------ learned reward
    def _learned_reward(self, observation: NDArray[np.float64], action: Any) -> float:
        from feature4irl_ros.core.reward_wrapper import action_dim_of, evaluate_features

        if self._theta is None:
            return math.nan
        width = action_dim_of(self._reward_features)
        actions = None
        if width:  # a reset state has no action: it gets the state part of the reward only
            given = np.asarray(action, dtype=np.float64).reshape(1, -1)
            actions = given if given.shape[1] == width else np.zeros((1, width))
        return float(evaluate_features(self._reward_features, observation[None, :], actions)[0] @ self._theta)

    def on_feature_set(self, msg: FeatureSetMsg) -> None:
        from feature4irl_ros.core.feature_set import FeatureSetError
        from feature4irl_ros.msgs.conversions import feature_set_from_msg

        try:
            feature_set = feature_set_from_msg(msg)
        except FeatureSetError as error:
            self.get_logger().error(f"ignored FeatureSet {msg.id}: {error}")
            return
        if feature_set.state_dim != self.state_dim:
            self.get_logger().error(
                f"ignored FeatureSet {feature_set.id}: it is for state size {feature_set.state_dim} "
                f"({feature_set.env_id or 'unknown task'}) but {self.env_id} has state size {self.state_dim}; "
                "run the selector on demonstrations of this task")
            return
        self.feature_set = feature_set
        self._feature_set_id = feature_set.id
        self._theta = None
        self.get_logger().info(f"FeatureSet {feature_set.id}: {', '.join(feature_set.names)}")
        self._apply_pending_weights()

    def on_learned_reward(self, msg: RewardWeights) -> None:
        """``irl/learned_reward``: the reward a finished run hands on (see the module docstring)."""
        self._take_weights(msg, handed_on=True)

    def on_reward_weights(self, msg: RewardWeights) -> None:
        """``irl/reward_weights``: one epoch's θ (see the module docstring)."""
        self._take_weights(msg, handed_on=False)

    @staticmethod
    def _describe(msg: RewardWeights, handed_on: bool) -> str:
        return f"the learned reward (epoch {msg.epoch})" if handed_on else f"RewardWeights of epoch {msg.epoch}"

    def _take_weights(self, msg: RewardWeights, handed_on: bool) -> None:
        order = (msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec, handed_on)
        if self._newest_weights is not None and order < self._newest_weights:
            self.get_logger().info(f"ignored {self._describe(msg, handed_on)}: older than the RewardWeights "
                                   "already taken")
            return
        self._newest_weights = order
        self._pending_weights = (msg, handed_on)
        self._apply_pending_weights()

    def _apply_pending_weights(self) -> None:
        if self._pending_weights is None:
            return
        msg, handed_on = self._pending_weights
        what = self._describe(msg, handed_on)
        if self.feature_set is None or msg.feature_set_id != self._feature_set_id:
            self.get_logger().info(f"{what} wait for FeatureSet {msg.feature_set_id}")  # applied when it arrives
            return
        from feature4irl_ros.core.reward_wrapper import reward_feature_variants

        names = tuple(msg.feature_names)
        # The irl node appends the constant feature "1" (a survival bonus / step penalty) by default, and
        # a_j² action features where the task learns a control cost.
        action_dims = [0]
        if isinstance(self.env.action_space, gym.spaces.Box):
            action_dims.append(int(np.prod(self.env.action_space.shape)))
        variants = reward_feature_variants(self.feature_set, action_dims, actuated_joints(self.env))
        matching = [f for f in variants if tuple(f.names) == names]
        if not matching or len(msg.weights) != len(names):
            self._pending_weights = None
            self._newest_weights = self._applied_weights  # an older valid one arriving late still counts
            self.get_logger().error(
                f"ignored {what}: features {list(names)} with {len(msg.weights)} "
                f"weights do not match FeatureSet {msg.feature_set_id} ({', '.join(self.feature_set.names)})")
            return
        self._pending_weights = None
        self._applied_weights = self._newest_weights
        self._reward_features = matching[0]
        self._theta = np.asarray(msg.weights, dtype=np.float64)
        source = "handed on" if handed_on else "from"
        self.get_logger().info(f"learned reward {source} epoch {msg.epoch}: "
                               + ", ".join(f"{n}={w:+.4g}" for n, w in zip(names, self._theta, strict=True)))

    def close(self, timeout_s: float = 5.0) -> None:
        """Waits until subscribers acknowledged everything published (RELIABLE), then logs the totals."""
        from rclpy.duration import Duration

        for publisher in (self.state_pub, self.episode_pub):
            if not self.context.ok():  # after a signal the context is shut down: nothing more can be delivered
                break
            try:
                publisher.wait_for_all_acked(Duration(seconds=timeout_s))
            except RuntimeError:  # rclpy's RCLError: a signal shut the context down while we waited
                if self.context.ok():
                    raise
                break
        self.get_logger().info(f"simulated {self.total_steps} steps, {self.finished_episodes} finished episodes, "
                               f"{self.rejected_actions} rejected actions, {self.duplicate_actions} repeated "
                               "answers ignored")


def _make_env(env_id: str) -> gym.Env:
    try:
        env = make_env(env_id)
    except ValueError as error:
        raise SimulatorError(f"{error}. Fix: -p env_id:=<a registered gymnasium id>, e.g. CartPole-v1") from error
    if not isinstance(env.observation_space, gym.spaces.Box):
        env.close()
        raise SimulatorError(f"{env_id} has observation space {env.observation_space}; the simulator needs a Box "
                             "(a real-valued state vector): wrap the env, e.g. with FlattenObservation")
    if not isinstance(env.action_space, (gym.spaces.Discrete, gym.spaces.Box)):
        env.close()
        raise SimulatorError(f"{env_id} has action space {env.action_space}; supported are Discrete and Box")
    return env


def main(args: list[str] | None = None) -> None:
    """``simulator --ros-args -p env_id:=CartPole-v1 -p seed:=0``; Ctrl-C/SIGTERM -> exit 0."""
    run_node(SimulatorNode, args, "simulator")
