"""Selector node: demonstrations in, the chosen reward features out.

Reads one or more bags (``bags``) — or, with ``live:=true``, collects ``live_episodes`` complete
episodes from ``sim/state`` — runs the automated selection (:mod:`feature4irl_ros.core.selection`)
and publishes the FeatureSet on ``irl/feature_set`` (latched: RELIABLE + TRANSIENT_LOCAL, depth 1,
so a subscriber that starts later still gets it). Also writes it to ``output_json`` and logs the
ranking. The selection runs in a worker thread, so the node answers parameter and graph queries
meanwhile; it keeps spinning after publishing so late subscribers are served. A selection parameter
that is not set takes the task table's ``selection`` section for ``env_id`` (``data/tasks.json``),
then SelectionConfig's default; one that is set (``-p``, even to its shown default) overrides both.
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from pathlib import Path
from typing import Any

import numpy as np
from feature4irl_msgs.msg import EnvState
from feature4irl_msgs.msg import FeatureSet as FeatureSetMsg
from rclpy.parameter import Parameter

from feature4irl_ros.core.selection import SelectionConfig
from feature4irl_ros.nodes.params import ParameterError, ParamSpec, declare_validated
from feature4irl_ros.nodes.qos import FEATURE_SET_TOPIC, LATCHED_QOS, STATE_QOS, STATE_TOPIC
from feature4irl_ros.nodes.runner import JobNode, run_node

PARAMS = (
    ParamSpec("bags", Parameter.Type.STRING_ARRAY, "demonstration bag folders or .mcap files (ignored with "
              "live:=true)"),
    ParamSpec("state_topic", "", "state topic in the bags ('' = /sim/state); a foreign bag's JointState/"
              "Float64MultiArray/Odometry topic works too"),
    ParamSpec("state_entries", Parameter.Type.STRING_ARRAY, "select from these named state entries only, e.g. "
              "the joint entries the learner's env observes (empty = every entry)"),
    ParamSpec("episode_topic", "", "foreign bags: topic whose messages mark episode starts"),
    ParamSpec("gap_s", 0.0, "foreign bags: split episodes at time gaps longer than this (0 = off)", minimum=0.0),
    ParamSpec("live", False, "collect episodes from sim/state instead of reading bags"),
    ParamSpec("live_episodes", 20, "complete episodes to collect in live mode", minimum=3),
    ParamSpec("env_id", "", "task label stored in the FeatureSet ('' = from the bag)"),
    ParamSpec("k", 0, "number of features to select (0 = automatic, by k_rule)", minimum=0, track_given=True),
    ParamSpec("k_rule", "elbow", "automatic k: knee of the sorted F-statistics (elbow) or the one-SE rule on "
              "cross-validated R² (cv)", choices=("elbow", "cv"), track_given=True),
    ParamSpec("degree", 2, "polynomial degree of the candidates", minimum=1, maximum=4, track_given=True),
    ParamSpec("include_constant", False, "add the constant feature '1' to the candidates", track_given=True),
    ParamSpec("aggregate", "", "trajectory features and labels: per-step means (mean) or the paper's sums (sum); "
              "'' = the task table's setting for env_id, else mean", choices=("", "mean", "sum"), track_given=True),
    ParamSpec("bandwidth", 0.0, f"KDE bandwidth on standardised states (0 = the default, {SelectionConfig.bandwidth})",
              minimum=0.0, track_given=True),
    ParamSpec("exact_up_to", SelectionConfig.exact_up_to or 0, "exact KDE (every state a reference) for bags of "
              "at most this many states; larger bags use the seeded approximation (0 = always approximate)",
              minimum=0, track_given=True),
    ParamSpec("redundancy_tolerance", SelectionConfig.redundancy_tolerance or 0.0, "drop a candidate that is a "
              "linear function of the constant and better-ranked kept candidates up to this relative residual"
              " (0 = keep every candidate)",
              minimum=0.0, maximum=0.99, track_given=True),
    ParamSpec("seed", 0, "seed of every random choice of the selection", minimum=0),
    ParamSpec("output_json", "", "write the FeatureSet here too ('' = do not write)"),
)


# parameter -> SelectionConfig field; 0 / '' stand for the field's None / rule default
_SELECTION_PARAMS: dict[str, Callable[[Any], Any]] = {
    "k": lambda value: value or None, "k_rule": str, "degree": int, "include_constant": bool, "aggregate": str,
    "bandwidth": lambda value: float(value) or SelectionConfig.bandwidth, "exact_up_to": lambda value: value or None,
    "redundancy_tolerance": lambda value: value or None,
}


def selection_overrides(params: dict[str, Any], given: Collection[str]) -> dict[str, Any]:
    """SelectionConfig overrides from the node's parameters: the seed, and every selection parameter in
    ``given`` (set with ``-p`` or since, even to its default); the others take the task table's
    ``selection`` section (then SelectionConfig's defaults). ``aggregate:=''`` names the table's."""
    overrides = {name: convert(params[name]) for name, convert in _SELECTION_PARAMS.items()
                 if name in given and not (name == "aggregate" and params[name] == "")}
    return {**overrides, "seed": params["seed"]}


class SelectorNode(JobNode):
    """Runs the selection once (in a worker) and serves the result on a latched topic."""

    def __init__(self) -> None:
        super().__init__("selector")
        self.params = declare_validated(self, PARAMS, read_only=("bags", "live", "state_topic"))
        self.publisher = self.create_publisher(FeatureSetMsg, FEATURE_SET_TOPIC, LATCHED_QOS)
        self.feature_set: Any = None
        self._live: dict[int, list[Any]] = {}
        self._complete: list[int] = []
        self._selecting = False
        if self.params["live"]:
            topic = self.create_subscription(EnvState, STATE_TOPIC, self._on_state, STATE_QOS).topic_name
            self.get_logger().info(f"collecting {self.params['live_episodes']} episodes from {topic}")
        elif not self.params["bags"]:
            raise ParameterError("parameter 'bags' is empty: pass bag folders, e.g. "
                                 "--ros-args -p bags:=\"['bags/CartPole-v1']\", or use -p live:=true")
        else:
            self._selecting = True
            self.start_worker(lambda: self._select(self._read_bags()), "selection")

    def _read_bags(self) -> Any:
        from feature4irl_ros.bags.reader import read_demonstrations

        bags = list(self.params["bags"])
        kwargs: dict[str, Any] = {"state_topic": self.params["state_topic"] or None}
        if self.params["episode_topic"]:
            kwargs["episode_topic"] = self.params["episode_topic"]
        if self.params["gap_s"]:
            kwargs["gap_s"] = self.params["gap_s"]
        demos = read_demonstrations(bags, **kwargs)
        self.get_logger().info(f"read {len(demos)} episodes, {demos.total_states} states from {', '.join(bags)}")
        return demos

    def _on_state(self, msg: EnvState) -> None:
        if self._selecting:
            return
        self._live.setdefault(msg.episode, []).append(msg)
        if (msg.terminated or msg.truncated) and msg.episode not in self._complete:
            self._complete.append(msg.episode)
            self.get_logger().info(f"episode {msg.episode} complete ({len(self._complete)}/"
                                   f"{self.params['live_episodes']})")
            if len(self._complete) >= self.params["live_episodes"]:
                self._selecting = True
                demos = self._live_demos()
                self.start_worker(lambda: self._select(demos), "selection")

    def _live_demos(self) -> Any:
        from feature4irl_ros.core.demos import Demonstrations, Episode

        episodes = []
        env_id = ""
        for index in self._complete:
            states = sorted({m.step: m for m in self._live[index]}.values(), key=lambda m: m.step)
            env_id = states[0].env_id
            episodes.append(Episode(states=np.array([m.observation for m in states]),
                                    actions=np.array([m.action for m in states[1:]]),
                                    rewards=np.array([m.reward for m in states[1:]]),
                                    terminated=states[-1].terminated, truncated=states[-1].truncated,
                                    metadata={"episode": index}))
        return Demonstrations(tuple(episodes), env_id=env_id)

    def _select(self, demos: Any) -> None:
        from feature4irl_ros.core.selection import select_features
        from feature4irl_ros.core.state_map import restrict_to_entries
        from feature4irl_ros.msgs.conversions import feature_set_to_msg

        p = self.params
        if p["state_entries"]:
            demos = restrict_to_entries(demos, p["state_entries"])
            self.get_logger().info(f"candidates from {len(p['state_entries'])} of the state entries: "
                                   + ", ".join(p["state_entries"]))
        self.get_logger().info(f"selecting features on {len(demos)} episodes")
        env_id = p["env_id"] or demos.env_id
        config = SelectionConfig.for_task(env_id, **selection_overrides(p, p.given))
        if config.aggregate != SelectionConfig.aggregate:
            self.get_logger().info(f"trajectory labels and features: {config.aggregate} over the states "
                                   f"({'parameter aggregate' if p['aggregate'] else f'task table, {env_id}'})")
        feature_set = select_features(demos, config, env_id=env_id)
        self.feature_set = feature_set
        ranking = sorted(zip(feature_set.candidate_names, feature_set.candidate_scores, strict=True),
                         key=lambda item: -np.nan_to_num(item[1], nan=-np.inf))
        self.get_logger().info("ranking (F-statistic): " + ", ".join(f"{n}={s:.1f}" for n, s in ranking))
        self.get_logger().info(f"selected ({feature_set.selection_rule}): {', '.join(feature_set.names)}; "
                               f"id {feature_set.id}")
        if p["output_json"]:
            path = Path(p["output_json"])
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(path.name + ".tmp")
            tmp.write_text(feature_set.to_json())
            tmp.replace(path)  # atomic: readers never see half a file
        msg = feature_set_to_msg(feature_set)
        msg.header.stamp = self.get_clock().now().to_msg()
        self.publisher.publish(msg)


def main(args: list[str] | None = None) -> None:
    run_node(SelectorNode, args, "selector")
