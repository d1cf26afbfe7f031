"""Expert node: drives the simulator with an SB3 policy and records the demonstrations to a bag.

For every new ``sim/state`` it sends one ``sim/action`` for that (episode, step); states it has
already answered (the simulator's start-up re-sends) get the same action again and are not recorded
twice; older ones are ignored. Episodes are recorded from their step-0 state on: states and episode
summaries as the CDR bytes that arrived (``raw=True`` subscriptions, nothing re-encoded) and actions
as the bytes this node published, under the root-namespace names ``/sim/state``, ``/sim/action`` and
``/demo/episode`` of the layout of ``feature4irl_ros.bags`` (whatever namespace the node runs in). After
``n_episodes`` complete episodes (terminal state and EpisodeSummary) the bag is finalised and the node
exits 0; Ctrl-C/SIGTERM finalise it too (the unfinished episode stays incomplete and readers skip it).
For a MuJoCo task the simulator's ``joint_states`` go in beside, as ``/joint_states``: each EnvState's
JointState (the same stamp) right before it.

The policy's spaces are checked against the first state (and the task's gymnasium spaces) before the
bag is created: a mismatch exits non-zero and leaves no bag. SB3 ``.zip`` files contain pickles, so
the policy is loaded only from the explicit ``policy`` path, after its ``policy_sha256`` (if given)
matched.
"""

from __future__ import annotations

import json
import pickle
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from feature4irl_msgs.msg import Action, EnvState, EpisodeSummary
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from feature4irl_ros.errors import InputError
from feature4irl_ros.msgs.typestore import type_name, typestore
from feature4irl_ros.nodes.params import EXECUTOR_PARAM, ParamSpec, declare_validated
from feature4irl_ros.nodes.qos import (
    ACTION_QOS,
    ACTION_TOPIC,
    EPISODE_QOS,
    EPISODE_TOPIC,
    JOINT_STATES_QOS,
    JOINT_STATES_TOPIC,
    STATE_QOS,
    STATE_TOPIC,
)
from feature4irl_ros.nodes.runner import JobNode, run_node

# Topic names in the bag: the root-namespace names every reader expects.
BAG_STATE, BAG_ACTION, BAG_EPISODE, BAG_JOINT_STATES = (
    f"/{topic}" for topic in (STATE_TOPIC, ACTION_TOPIC, EPISODE_TOPIC, JOINT_STATES_TOPIC))
# order of messages that share a log time inside an episode: a JointState goes before its EnvState
_BAG_ORDER = {BAG_JOINT_STATES: 0, BAG_STATE: 1, BAG_ACTION: 2, BAG_EPISODE: 3}
_UNMATCHED_JOINT_STATES = 1000  # joint states kept while their EnvState has not arrived
# How long to wait for the last episode's EpisodeSummary after its terminal state.
SUMMARY_GRACE_S = 2.0


class ExpertError(InputError):
    """The policy does not fit the simulated task, or a file is unusable; the message names the fix."""


def _policy_file(value: Any) -> str | None:
    if not str(value):
        return "is required: pass the SB3 policy zip, e.g. -p policy:=bags/experts/CartPole-v1/policy.zip"
    return None if Path(value).is_file() else f"names no file ({value}): pass the path of an SB3 .zip policy"


def _new_bag(value: Any) -> str | None:
    if not str(value):
        return "is required: pass a new bag directory, e.g. -p bag_path:=bags/my_demos"
    return (f"names an existing path ({value}): bags are never overwritten; choose a new directory"
            if Path(value).exists() else None)


def _optional_file(value: Any) -> str | None:
    return None if not str(value) or Path(value).is_file() else f"names no file ({value})"


PARAMS = (
    ParamSpec("policy", "", "SB3 .zip policy to act with (required; contains pickles: load only files you trust)",
              validator=_policy_file),
    ParamSpec("algo", "auto", "algorithm of the policy file", choices=("auto", "ppo", "sac")),
    ParamSpec("n_episodes", 10, "complete episodes to record before finalising the bag and exiting 0", minimum=1),
    ParamSpec("bag_path", "", "bag directory to create (required; must not exist)", validator=_new_bag),
    ParamSpec("deterministic", True, "act with the policy's mode (false: sample, seeded by 'seed')"),
    ParamSpec("policy_sha256", "", "expected SHA-256 of the policy file, verified before loading ('' = no check)"),
    ParamSpec("vecnormalize", "", "observation statistics applied when acting: a .pkl from VecNormalize.save "
              "(unpickled: trusted files only) or an obs_rms.json ('' = obs_rms.json beside the policy, if any)",
              validator=_optional_file),
    ParamSpec("seed", 0, "seed of sampled actions", minimum=0),
    ParamSpec("reproducible", False, "log times = header stamps, actions stamped like the state they answer, "
              "one chunk per episode written once its summary arrived: with the simulator's "
              "stamp_clock:=simulated the same seeds give the same bag bytes (an unfinished episode is "
              "written at shutdown, lost on SIGKILL)"),
    EXECUTOR_PARAM,
)


def load_policy(path: str, *, algo: str, sha256: str, vecnormalize: str) -> Any:
    """``ExpertPolicy`` from explicit paths; ``vecnormalize`` overrides the statistics beside the zip."""
    from feature4irl_ros.core.experts import ExpertPolicy, ObsStats

    try:  # ExpertPolicy.load reports a bad file (hash, format, statistics) as ValueError
        if vecnormalize.endswith(".json"):
            return ExpertPolicy.load(path, algo=algo, expected_sha256=sha256 or None, obs_rms_path=vecnormalize)
        policy = ExpertPolicy.load(path, algo=algo, expected_sha256=sha256 or None)
    except (ValueError, FileNotFoundError) as error:
        raise ExpertError(str(error)) from error
    if vecnormalize:
        if not Path(vecnormalize).is_file():
            raise ExpertError(f"vecnormalize file '{vecnormalize}' not found: pass the .pkl written by "
                              "VecNormalize.save or the obs_rms.json written by train-expert")
        with open(vecnormalize, "rb") as handle:
            stats = pickle.load(handle)  # explicit path only, like the policy itself
        rms = getattr(stats, "obs_rms", None)
        if rms is not None and not isinstance(rms, dict):  # a pickled VecNormalize
            policy.obs_rms, policy.clip_obs, policy.epsilon = rms, float(stats.clip_obs), float(stats.epsilon)
        elif isinstance(stats, dict) and {"mean", "var"} <= set(stats):
            policy.obs_rms = ObsStats(np.asarray(stats["mean"]), np.asarray(stats["var"]))
            policy.clip_obs = float(stats.get("clip_obs", policy.clip_obs))
        else:
            raise ExpertError(f"vecnormalize file '{vecnormalize}' holds neither a VecNormalize nor a "
                              "{'mean', 'var'} dict: pass the file written by VecNormalize.save")
        try:
            policy.check_obs_stats(vecnormalize)
        except ValueError as error:
            raise ExpertError(str(error)) from error
    return policy


def check_spaces(policy: Any, env_id: str, state_dim: int) -> None:
    """Raises :class:`ExpertError` when the policy's observation/action spaces do not fit ``env_id``."""
    from feature4irl_ros.core.tasks import make_env

    obs_space, act_space = policy.observation_space, policy.action_space
    fix = f"pass a policy trained on {env_id} (-p policy:=...)"
    if not isinstance(obs_space, gym.spaces.Box) or int(np.prod(obs_space.shape)) != state_dim:
        raise ExpertError(f"the policy expects observations {obs_space} but the simulator's {env_id} "
                          f"publishes states of size {state_dim}: {fix}")
    try:
        env = make_env(env_id)
    except ValueError:
        return  # a task this process cannot build: the state size is all that can be checked
    try:
        env_act = env.action_space
        if isinstance(env_act, gym.spaces.Discrete) and isinstance(act_space, gym.spaces.Discrete):
            same = env_act.n == act_space.n and env_act.start == act_space.start
        else:
            same = type(env_act) is type(act_space) and env_act.shape == act_space.shape
        if not same:
            raise ExpertError(f"the policy's action space {act_space} does not fit {env_id}'s {env_act}: {fix}")
    finally:
        env.close()


def _has_joint_state(env_id: str) -> bool:
    """True for a MuJoCo task whose simulator publishes ``joint_states`` (hinge and slide joints only)."""
    from feature4irl_ros.core.joint_state import published_joints
    from feature4irl_ros.core.tasks import make_env

    try:
        env = make_env(env_id)
    except InputError:
        return False
    try:
        return bool(published_joints(env))
    finally:
        env.close()


def _stamp_ns(header: Any) -> int:
    """A message header's stamp in ns."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


class ExpertNode(JobNode):
    """Acts on ``sim/state`` and records ``n_episodes`` episodes; see the module docstring."""

    def __init__(self) -> None:
        super().__init__("expert")
        self.params = declare_validated(
            self, PARAMS, read_only=("policy", "algo", "bag_path", "deterministic", "policy_sha256", "vecnormalize",
                                     "seed", "reproducible", "executor"))
        p = self.params
        self.executor_kind = p["executor"]
        import torch  # after the parameter checks: bad input fails without the slow import

        torch.set_num_threads(1)
        self.get_logger().info(f"loading policy {p['policy']} (SB3 zips contain pickles: only files you trust)")
        self.policy = load_policy(p["policy"], algo=p["algo"], sha256=p["policy_sha256"],
                                  vecnormalize=p["vecnormalize"])
        torch.manual_seed(int(p["seed"]))  # the fallback path samples with torch
        from feature4irl_ros.core.numpy_policy import compile_actor

        self.actor = compile_actor(self.policy, deterministic=bool(p["deterministic"]), seed=int(p["seed"]))
        self.get_logger().info(f"acting with {'numpy ' + self.actor.kind if self.actor else 'SB3 predict'}, "
                               f"deterministic={p['deterministic']}")

        self.action_pub = self.create_publisher(Action, ACTION_TOPIC, ACTION_QOS)
        self.state_sub = self.create_subscription(EnvState, STATE_TOPIC, self.on_state, STATE_QOS, raw=True)
        self.episode_sub = self.create_subscription(EpisodeSummary, EPISODE_TOPIC, self.on_episode, EPISODE_QOS,
                                                    raw=True)
        self.joint_sub = self.create_subscription(JointState, JOINT_STATES_TOPIC, self.on_joint_state,
                                                  JOINT_STATES_QOS, raw=True)
        self.create_timer(0.1, self._check_finished)

        self.writer: Any = None
        self._last_key: tuple[int, int] | None = None
        self._answered: tuple[tuple[int, int] | None, bytes] = (None, b"")  # last (episode, step) and its Action
        self._recording: int | None = None  # episode being recorded
        self._recorded: set[int] = set()  # episodes whose step 0 was recorded
        self._complete: list[int] = []  # recorded episodes that reached a terminal state
        self._summaries: set[int] = set()
        self._reproducible = bool(p["reproducible"])
        # reproducible mode: episode -> its (topic, CDR, log time) messages, written in episode order
        self._pending: dict[int, list[tuple[str, bytes, int]]] = {}
        self._pending_summary: dict[int, tuple[str, bytes, int]] = {}
        # MuJoCo tasks: each recorded EnvState's JointState (same stamp) is recorded before it
        self._record_joints = False
        self._joint_by_stamp: dict[int, bytes] = {}  # received, its EnvState not yet recorded
        self._awaiting_joint: dict[int, tuple[int, int]] = {}  # stamp -> (episode, log time) of a recorded EnvState
        self._finishing_since: float | None = None
        self.actions_sent = 0
        self.states_recorded = 0
        self.actions_recorded = 0
        self.get_logger().info(f"waiting for {self.state_sub.topic_name}; recording {p['n_episodes']} episodes "
                               f"to {p['bag_path']}")

    # ------------------------------------------------------------------ acting and recording
    def on_state(self, raw: bytes) -> None:
        msg = deserialize_message(raw, EnvState)
        key = (msg.episode, msg.step)
        last = self._last_key
        if last is not None and key <= last:
            if key == self._answered[0]:
                self.action_pub.publish(self._answered[1])  # re-sent state: our answer may have been missed
            return
        if last is None and not self._accept_task(msg):
            return
        self._last_key = key
        if self._finishing_since is not None:
            return
        now = _stamp_ns(msg.header) if self._reproducible \
            else time.time_ns()
        if msg.step == 0 and self._recording is None:
            self._recording = msg.episode
            self._recorded.add(msg.episode)
        recording = self._recording == msg.episode
        if recording:
            if self._record_joints:
                stamp = _stamp_ns(msg.header)
                joint_state = self._joint_by_stamp.pop(stamp, None)
                if joint_state is not None:
                    self._write(msg.episode, BAG_JOINT_STATES, joint_state, now)
                else:
                    self._awaiting_joint[stamp] = (msg.episode, now)
            self._write(msg.episode, BAG_STATE, raw, now)
            self.states_recorded += 1
        elif msg.step > 0 and not self._recorded:
            self.get_logger().info(f"joined episode {msg.episode} at step {msg.step}: recording starts with the "
                                   "next episode", once=True)
        if msg.terminated or msg.truncated:
            if recording:
                self._complete.append(msg.episode)
                self._write_finished_episodes()
                self._recording = None
                self.get_logger().info(f"episode {msg.episode}: {msg.step} steps "
                                       f"({len(self._complete)}/{self.params['n_episodes']})")
                if len(self._complete) >= int(self.params["n_episodes"]):
                    self._finishing_since = time.monotonic()
                    self._check_finished()
            return
        observation = np.frombuffer(msg.observation, dtype=np.float64)[None, :]
        action = self.actor.act(observation) if self.actor is not None else self.policy.act(
            observation, deterministic=bool(self.params["deterministic"]))
        cdr = self._action_cdr(msg.episode, msg.step, np.asarray(action[0], dtype=np.float64).ravel(), now)
        self.action_pub.publish(cdr)
        self._answered = (key, cdr)
        self.actions_sent += 1
        if recording:
            self._write(msg.episode, BAG_ACTION, cdr, now)
            self.actions_recorded += 1

    def _action_cdr(self, episode: int, step: int, data: np.ndarray, stamp_ns: int) -> bytes:
        """The Action as CDR, published and recorded as these same bytes.

        Serialised by the project's rosbags typestore: it zeroes the alignment padding, which
        rclpy's ``serialize_message`` leaves uninitialised (reproducible bags must be byte-identical).
        """
        types = typestore().types
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        header = types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                                              frame_id="")
        answer = types[type_name("Action")](header=header, episode=episode, step=step, data=data)
        return bytes(typestore().serialize_cdr(answer, type_name("Action")))

    def on_episode(self, raw: bytes) -> None:
        msg = deserialize_message(raw, EpisodeSummary)
        if msg.episode in self._recorded and msg.episode not in self._summaries and self.writer is not None:
            stamp = _stamp_ns(msg.header)
            if self._reproducible:  # may arrive before the episode's terminal state: written after it
                self._pending_summary[msg.episode] = (BAG_EPISODE, bytes(raw), stamp)
            else:
                self.writer.write_cdr(BAG_EPISODE, raw, time.time_ns())
            self._summaries.add(msg.episode)
            self._write_finished_episodes()
            self._check_finished()

    def on_joint_state(self, raw: bytes) -> None:
        """Records the JointState of a recorded EnvState (they arrive on two topics in either order)."""
        if not self._record_joints:
            return
        msg = deserialize_message(raw, JointState)
        stamp = _stamp_ns(msg.header)
        waiting = self._awaiting_joint.pop(stamp, None)
        if waiting is None:
            self._joint_by_stamp[stamp] = bytes(raw)
            while len(self._joint_by_stamp) > _UNMATCHED_JOINT_STATES:  # of states never recorded
                del self._joint_by_stamp[next(iter(self._joint_by_stamp))]
            return
        episode, log_time = waiting
        if not self._reproducible or episode in self._pending:
            self._write(episode, BAG_JOINT_STATES, raw, log_time)
        self._write_finished_episodes()

    def _write(self, episode: int, topic: str, raw: bytes, log_time_ns: int) -> None:
        if self._reproducible:
            self._pending.setdefault(episode, []).append((topic, bytes(raw), log_time_ns))
        else:
            self.writer.write_cdr(topic, raw, log_time_ns)

    def _write_finished_episodes(self, *, all_pending: bool = False) -> None:
        """Reproducible mode: writes buffered episodes in episode order, one flushed chunk each.

        An episode is written once its terminal state and its summary are in (they arrive on two
        topics in either order); ``all_pending`` writes the rest too (shutdown).
        """
        while self._pending:
            episode = min(self._pending)
            if not all_pending and (episode not in self._summaries or episode not in self._complete
                                    or any(e == episode for e, _ in self._awaiting_joint.values())):
                return
            messages = self._pending.pop(episode)
            if self._record_joints:  # a late JointState was appended: put it before its EnvState
                messages.sort(key=lambda message: (message[2], _BAG_ORDER[message[0]]))
            summary = self._pending_summary.pop(episode, None)
            self.writer.write_many(messages + ([summary] if summary is not None else []))
            self.writer.flush()

    def _accept_task(self, msg: EnvState) -> bool:
        """First state: check the policy against the task, then create the bag. False = stop (exit 2)."""
        try:
            check_spaces(self.policy, msg.env_id, len(msg.observation))
        except ExpertError as error:
            self.get_logger().fatal(f"{error}; no bag was written")
            self.finish(2)
            return False
        self.writer = self._open_bag(msg.env_id)
        return True

    def _open_bag(self, env_id: str) -> Any:
        from feature4irl_ros.bags.writer import BagWriter
        from feature4irl_ros.core.experts import sha256_of
        from feature4irl_ros.core.tasks import known_tasks, task_settings

        names = task_settings(env_id).get("state_names", []) if env_id in known_tasks() else []
        p = self.params
        # Reproducible bags are chunked per episode, not by the wall-clock flush timer.
        writer = BagWriter(p["bag_path"], flush_every_s=0.0 if self._reproducible else 1.0, custom_data={
            "env_id": env_id, "state_names": json.dumps(names), "recorded_by": "feature4irl_ros expert node",
            "policy": str(p["policy"]), "policy_sha256": sha256_of(Path(p["policy"])),
            "deterministic": json.dumps(bool(p["deterministic"])), "seed": str(p["seed"]),
            "reproducible": json.dumps(self._reproducible),
        })
        writer.add_topic(BAG_STATE, "EnvState")
        writer.add_topic(BAG_ACTION, "Action")
        writer.add_topic(BAG_EPISODE, "EpisodeSummary")
        if _has_joint_state(env_id):
            writer.add_topic(BAG_JOINT_STATES, "sensor_msgs/msg/JointState")
            self._record_joints = True
        self.get_logger().info(f"recording {env_id} to {p['bag_path']}")
        return writer

    def _check_finished(self) -> None:
        if self._finishing_since is None or self.finished.done():
            return
        missing = [e for e in self._complete if e not in self._summaries]
        if missing and time.monotonic() - self._finishing_since < SUMMARY_GRACE_S:
            return
        if missing:
            self.get_logger().warning(f"no EpisodeSummary for episodes {missing} within {SUMMARY_GRACE_S} s; "
                                      "finalising the bag without them")
        self.finish()

    def close(self) -> None:
        """Finalises the bag (idempotent) and logs the totals."""
        if self.writer is not None:
            if not self.writer.closed:
                self._write_finished_episodes(all_pending=True)
            self.writer.close()
        self.get_logger().info(
            f"sent {self.actions_sent} actions; recorded {self.states_recorded} states, {self.actions_recorded} "
            f"actions, {len(self._summaries)} episode summaries, {len(self._complete)} complete episodes"
            + (f" to {self.params['bag_path']}" if self.writer is not None else " (no bag)"))


def main(args: list[str] | None = None) -> None:
    """``expert --ros-args -p policy:=policy.zip -p bag_path:=bags/new -p n_episodes:=10``."""
    run_node(ExpertNode, args, "expert")
