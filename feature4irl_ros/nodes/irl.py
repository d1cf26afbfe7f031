"""IRL node: waits for a FeatureSet, runs MaxEnt IRL on the expert bags, publishes reward weights.

Subscribes ``irl/feature_set`` (latched) unless ``feature_set_json`` names a file; publishes
``irl/reward_weights`` (latched, θ after every epoch), ``irl/learned_reward`` (latched, once the run
ends: the reward it hands on, ``IrlConfig.returned_reward``) and ``irl/status`` (``expert_return_mean``: the
demonstrations' mean true return, NaN for bags without rewards). Training runs in a worker thread
so the node keeps answering parameter and graph queries; a restart with the same ``run_dir``
resumes from the last complete epoch. Ctrl-C/SIGTERM stops at the next environment step; completed
epochs are already checkpointed.
"""

from __future__ import annotations

import math
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
from feature4irl_msgs.msg import FeatureSet as FeatureSetMsg
from feature4irl_msgs.msg import IrlStatus, RewardWeights
from rclpy.parameter import Parameter

from feature4irl_ros.errors import InputError, MissingFileError
from feature4irl_ros.nodes.params import ParameterError, ParamSpec, declare_validated
from feature4irl_ros.nodes.qos import (
    FEATURE_SET_TOPIC,
    LATCHED_QOS,
    LEARNED_REWARD_TOPIC,
    REWARD_WEIGHTS_TOPIC,
    STATUS_QOS,
    STATUS_TOPIC,
)
from feature4irl_ros.nodes.runner import JobNode, run_node

PARAMS = (
    ParamSpec("bags", Parameter.Type.STRING_ARRAY, "expert bag folders or .mcap files (required)"),
    ParamSpec("state_topic", "", "state topic in the bags ('' = /sim/state); a JointState topic's joint names are "
              "mapped onto the env's observation (the task table's state_names)"),
    ParamSpec("feature_set_json", "", "read the FeatureSet from this file instead of irl/feature_set"),
    ParamSpec("env_id", "", "gymnasium id ('' = the FeatureSet's env id)"),
    ParamSpec("seed", 0, "run seed (θ init, policy, envs)", minimum=0),
    ParamSpec("epochs", 0, "IRL epochs (0 = task table)", minimum=0),
    ParamSpec("timesteps_per_epoch", 0, "policy training steps per epoch (0 = default)", minimum=0),
    ParamSpec("num_rollouts", 20, "rollouts per epoch for the learner's feature expectations", minimum=1),
    ParamSpec("retrain", "warm", "policy retraining: warm (continue) or fresh (new policy each epoch)",
              choices=("warm", "fresh")),
    ParamSpec("learning_rate", 0.0, "θ learning rate α (0 = task table)", minimum=0.0),
    ParamSpec("learning_decay", 0.0, "α decay per epoch (0 = task table)", minimum=0.0, maximum=1.0),
    ParamSpec("feature_scaling", "", "features as given (none) or divided by their spread over the expert states "
              "(expert_std); '' = task table", choices=("", "none", "expert_std")),
    ParamSpec("feature_gamma", 0.0, "discount of the feature expectations, 1 = plain sums (0 = task table)",
              minimum=0.0, maximum=1.0),
    ParamSpec("theta_init", "", "initial θ: uniform (U[-1, 1] from the seed) or zero; '' = task table",
              choices=("", "uniform", "zero")),
    ParamSpec("action_features", "", "reward terms of the action: none, or squares (a_j² per action entry, a "
              "learned control cost; continuous actions); '' = task table", choices=("", "none", "squares")),
    ParamSpec("returned_reward", "", "the reward published on irl/learned_reward at the end: best_gap (the one the "
              "returned policy trained on) or epoch_mean (the mean of every epoch's); '' = task table",
              choices=("", "best_gap", "epoch_mean")),
    ParamSpec("stop_rel_gap", 0.0, "stop once ‖μ_e − μ_a‖/‖μ_e‖ stays below this for 3 epochs (0 = off)",
              minimum=0.0),
    ParamSpec("max_wall_s", 0.0, "start no epoch that would end after this many seconds (0 = no limit)",
              minimum=0.0),
    ParamSpec("run_dir", "", "checkpoint folder ('' = runs/irl-<time>)"),
    ParamSpec("resume", True, "resume from run_dir's last complete epoch when it has one"),
    ParamSpec("exit_when_done", False, "exit (code 0) after the last epoch instead of spinning on"),
)


class IrlNodeError(InputError):
    """The FeatureSet cannot be trained on as given; the message names the fix."""


class IrlNode(JobNode):
    """Glue between the graph and :class:`feature4irl_ros.core.maxent.MaxEntIRL`."""

    def __init__(self) -> None:
        super().__init__("irl")
        self.params = declare_validated(self, PARAMS, read_only=("bags", "run_dir", "seed", "env_id",
                                                                 "feature_set_json", "state_topic"))
        self.weights_pub = self.create_publisher(RewardWeights, REWARD_WEIGHTS_TOPIC, LATCHED_QOS)
        self.learned_reward_pub = self.create_publisher(RewardWeights, LEARNED_REWARD_TOPIC, LATCHED_QOS)
        self.status_pub = self.create_publisher(IrlStatus, STATUS_TOPIC, STATUS_QOS)
        self.stop = threading.Event()
        self._worker: threading.Thread | None = None
        self._feature_set: Any = None
        self._started = time.perf_counter()
        self._env_id = ""
        self._epochs = 0
        self._expert_return = math.nan
        bags = list(self.params["bags"])
        if not bags:
            raise ParameterError("parameter 'bags' is empty: pass the expert bag(s), "
                                 "e.g. --ros-args -p bags:=\"['bags/CartPole-v1']\"")
        for bag in bags:
            if not Path(bag).exists():
                raise MissingFileError(f"bag '{bag}' not found: record one with the expert node or pass an "
                                       "existing bag folder/.mcap in 'bags'")
        self._bags = bags
        if self.params["feature_set_json"]:
            from feature4irl_ros.core.feature_set import FeatureSet

            path = Path(self.params["feature_set_json"])
            if not path.is_file():
                raise MissingFileError(f"feature_set_json '{path}' not found: run the selector first")
            self._start(FeatureSet.from_json(path.read_text()))
        else:
            topic = self.create_subscription(FeatureSetMsg, FEATURE_SET_TOPIC, self._on_feature_set,
                                             LATCHED_QOS).topic_name
            self.get_logger().info(f"waiting for a FeatureSet on {topic}")
            self._publish_status("waiting_for_features", 0)

    def _on_feature_set(self, msg: FeatureSetMsg) -> None:
        from feature4irl_ros.msgs.conversions import feature_set_from_msg

        if self._worker is not None:
            if self._feature_set is not None and msg.id != self._feature_set.id:
                self.get_logger().warning(f"ignoring FeatureSet {msg.id}: already training on {self._feature_set.id}; "
                                          "restart the node with a new run_dir to learn on it")
            return
        try:
            self._start(feature_set_from_msg(msg))
        except InputError as error:
            self.get_logger().error(f"FeatureSet {msg.id} rejected: {error}")

    def _start(self, feature_set: Any) -> None:
        self._feature_set = feature_set
        self._env_id = self.params["env_id"] or feature_set.env_id
        if not self._env_id:
            raise IrlNodeError("the FeatureSet carries no env id: set parameter env_id to the gymnasium id")
        self.get_logger().info(f"FeatureSet {feature_set.id}: {', '.join(feature_set.names)}")
        self._worker = self.start_worker(self._train, "irl-train")

    def _irl(self) -> Any:
        from feature4irl_ros.bags.reader import read_demonstrations
        from feature4irl_ros.core.learners import LearnerConfig
        from feature4irl_ros.core.maxent import IrlConfig, MaxEntIRL
        from feature4irl_ros.core.state_map import fit_to_observation
        from feature4irl_ros.core.tasks import task_settings

        p = self.params
        self._publish_status("loading", 0)
        demos = read_demonstrations(self._bags, state_topic=p["state_topic"] or None)
        features, demos = fit_to_observation(self._feature_set, demos, self._env_id,
                                             task_settings(self._env_id).get("state_names", []))
        if features is not self._feature_set:
            self.get_logger().info(f"reward features mapped by name onto {self._env_id}'s observation: "
                                   f"{', '.join(features.names)}")
        returns = demos.true_returns()
        if np.isfinite(returns).any():
            self._expert_return = float(np.nanmean(returns))
        irl_overrides: dict[str, Any] = {"num_rollouts": p["num_rollouts"]}
        for name in ("epochs", "learning_rate", "learning_decay", "stop_rel_gap", "max_wall_s", "feature_scaling",
                     "feature_gamma", "theta_init", "returned_reward"):
            if p[name]:
                irl_overrides[name] = p[name]
        if p["action_features"]:
            irl_overrides["action_features"] = "" if p["action_features"] == "none" else p["action_features"]
        learner_overrides: dict[str, Any] = {"retrain": p["retrain"]}
        if p["timesteps_per_epoch"]:
            learner_overrides["timesteps_per_epoch"] = p["timesteps_per_epoch"]
        irl_config = IrlConfig.from_task(self._env_id, **irl_overrides)
        self._epochs = irl_config.epochs
        run_dir = Path(p["run_dir"] or f"runs/irl-{time.strftime('%Y%m%d-%H%M%S')}")
        return MaxEntIRL(self._env_id, features, demos, seed=p["seed"], irl=irl_config,
                         learner=LearnerConfig.from_task(self._env_id, **learner_overrides), run_dir=run_dir,
                         on_epoch=self._on_epoch, on_phase=lambda phase, epoch: self._publish_status(phase, epoch),
                         stop=self.stop)

    def _train(self) -> None:
        """Worker: an exception ends the node with it (after a "failed" status on the graph)."""
        try:
            irl = self._irl()
            resume = bool(self.params["resume"]) and irl.run_dir is not None and irl.run_dir.latest_epoch() is not None
            if resume:
                self.get_logger().info(f"resuming {irl.run_dir.path} from epoch {irl.run_dir.latest_epoch()}")
            result = irl.run(resume=resume)
        except BaseException:
            self._publish_status("failed", 0)
            raise
        phase = "stopped" if result.stopped else "done"
        if result.history:
            self._publish_learned_reward(result, irl.irl.returned_reward)
        self._publish_status(phase, len(result.history))
        self.get_logger().info(f"IRL {phase} after {len(result.history)} epoch(s) in {result.wall_s:.1f} s")
        if self.params["exit_when_done"]:
            self.finish()

    def _weights_msg(self, stats: Any, weights: Any, reward_scale: float) -> Any:
        """RewardWeights of epoch ``stats`` (its names, number, learning rate and gap) with these weights."""
        msg = RewardWeights()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.feature_set_id = self._feature_set.id
        msg.env_id = self._env_id
        msg.feature_names = list(stats.feature_names)  # the FeatureSet's names, plus "1" when a constant is added
        msg.weights = [float(w) for w in weights]
        msg.epoch = int(stats.epoch)
        msg.learning_rate = float(stats.learning_rate)
        msg.gap_norm = float(stats.gap_norm)
        msg.reward_scale = float(reward_scale)
        return msg

    @staticmethod
    def _terms(msg: Any) -> str:
        return ", ".join(f"{n}={w:+.3f}" for n, w in zip(msg.feature_names, msg.weights, strict=True))

    def _on_epoch(self, stats: Any) -> None:
        msg = self._weights_msg(stats, stats.theta, stats.reward_scale)
        if self.context.ok():  # a signal shut the context down: the epoch is checkpointed all the same
            self.weights_pub.publish(msg)
        self.get_logger().info(f"epoch {stats.epoch}: true return {stats.true_return_mean:.1f}, "
                               f"gap {stats.gap_norm:.3f}, θ = {self._terms(msg)}")
        self._publish_status("epoch_done", int(stats.epoch), stats)

    def _publish_learned_reward(self, result: Any, rule: str) -> None:
        """The reward the run hands on: ``epoch`` is the best-gap epoch (``best_gap``) or the last epoch
        averaged (``epoch_mean``), ``gap_norm`` and ``learning_rate`` that epoch's."""
        epoch = result.best_epoch if rule == "best_gap" else result.history[-1].epoch
        stats = next(h for h in result.history if h.epoch == epoch)
        msg = self._weights_msg(stats, result.reward_theta, result.reward_scale)
        if self.context.ok():
            self.learned_reward_pub.publish(msg)
        self.get_logger().info(f"learned reward ({rule}, epoch {epoch}, scale {result.reward_scale:.4f}): "
                               f"{self._terms(msg)}")

    def _publish_status(self, phase: str, epoch: int, stats: Any = None) -> None:
        if not self.context.ok():
            return
        nan = float("nan")
        msg = IrlStatus()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.env_id = self._env_id
        msg.epoch = int(epoch)
        msg.num_epochs = int(self._epochs)
        msg.phase = phase
        msg.wall_s = time.perf_counter() - self._started
        msg.env_steps = int(stats.env_steps) if stats is not None else 0
        msg.true_return_mean = float(stats.true_return_mean) if stats is not None else nan
        msg.true_return_std = float(stats.true_return_std) if stats is not None else nan
        msg.learned_return_mean = float(stats.learned_return_mean) if stats is not None else nan
        msg.gap_norm = float(stats.gap_norm) if stats is not None else nan
        msg.wasserstein = float(stats.wasserstein) if stats is not None else nan
        msg.expert_return_mean = self._expert_return
        self.status_pub.publish(msg)


    def close(self) -> None:
        """Stops training at the next environment step; completed epochs are checkpointed already."""
        self.stop.set()
        if self._worker is not None:
            self._worker.join(timeout=60)


def main(args: list[str] | None = None) -> None:
    run_node(IrlNode, args, "irl")
