"""``feature4irl pipeline``: the whole graph, end to end, on a private ROS domain.

1. simulator + expert processes record a fresh demonstration bag with the shipped expert;
2. selector process reads the bag and publishes the FeatureSet (latched);
3. irl process receives it, runs MaxEnt IRL, publishes RewardWeights / IrlStatus per epoch;
4. this process evaluates the learned policy on the true reward and prints a summary.

Everything lands in one run folder: ``bag/``, ``feature_set.json``, ``irl/`` (checkpoints),
``summary.json`` and PNG plots.
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from pathlib import Path
from typing import Any

from feature4irl_ros.cli.record import PipelineError, Stage, private_ros_env, record_demonstrations, venv_bin
from feature4irl_ros.core.tasks import task_settings
from feature4irl_ros.locate import expert_dir, work_dir

# Used where the task table has no "pipeline" entry for the task.
PIPELINE_DEFAULTS = {"episodes": 50, "epochs": 10, "timesteps_per_epoch": 10000, "stop_rel_gap": 0.0,
                     "max_irl_s": 0.0}


def resolve_expert(env_id: str, run_dir: Path, *, seed: int, progress: bool,
                   expert_timesteps: int | None = None) -> tuple[Path, str]:
    """The shipped expert of ``env_id`` (path, sha256), or a quick-trained one in the run folder.

    ``progress``: SB3's progress bar on a terminal; otherwise (and in logs) a progress line every 30 s.
    """
    stats_path = expert_dir(env_id) / "stats.json"
    if stats_path.is_file():
        stats = json.loads(stats_path.read_text())
        return stats_path.parent / "policy.zip", str(stats["sha256"]["policy.zip"])
    from feature4irl_ros.cli.train_expert import train_and_save

    settings = task_settings(env_id)["expert"]
    print(f"[pipeline] no shipped expert for {env_id}: training one with the true reward "
          f"({settings['algo'].upper()}, {expert_timesteps or settings['total_timesteps']:,} steps, seed {seed}; "
          "a progress line every 30 s)", flush=True)
    bar = progress and sys.stderr.isatty()  # a progress bar says nothing in a log file
    stats = train_and_save(env_id, seed=seed, out_dir=run_dir / "expert", eval_episodes=20, progress=bar,
                           total_timesteps=expert_timesteps)
    print(f"[pipeline] expert: {stats['mean_return']:.1f} ± {stats['std_return']:.1f} on 20 held-out seeds, "
          f"{stats['train_wall_s']:.0f} s", flush=True)
    return run_dir / "expert" / "policy.zip", str(stats["sha256"]["policy.zip"])


class _Progress:
    """Listens to /irl/status and /irl/reward_weights on the private domain and prints one line per event."""

    def __init__(self, domain_env: dict[str, str]) -> None:
        self.statuses: list[dict[str, Any]] = []
        self.weights: list[dict[str, Any]] = []
        self._domain_env = domain_env
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._last_phase = ""

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="pipeline-progress", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        import rclpy
        from feature4irl_msgs.msg import IrlStatus, RewardWeights
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        from feature4irl_ros.nodes.qos import LATCHED_QOS, STATUS_QOS

        context = Context()
        # The domain is read from the environment at init: use the children's private one.
        rclpy.init(context=context, domain_id=int(self._domain_env["ROS_DOMAIN_ID"]))
        node = rclpy.create_node("pipeline_progress", context=context)
        node.create_subscription(IrlStatus, "/irl/status", self._on_status, STATUS_QOS)
        node.create_subscription(RewardWeights, "/irl/reward_weights", self._on_weights, LATCHED_QOS)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        try:
            while not self._stop.is_set():
                executor.spin_once(timeout_sec=0.2)
        finally:
            executor.shutdown()
            node.destroy_node()
            context.try_shutdown()

    def _on_status(self, msg: Any) -> None:
        entry = {"epoch": msg.epoch, "phase": msg.phase, "env_steps": msg.env_steps,
                 "true_return_mean": msg.true_return_mean, "learned_return_mean": msg.learned_return_mean,
                 "gap_norm": msg.gap_norm, "wall_s": msg.wall_s}
        self.statuses.append(entry)
        if msg.phase == "epoch_done":
            # the rollouts' stochastic true return; the summary's per-epoch figures are the held-out evaluation
            print(f"[irl] epoch {msg.epoch}/{msg.num_epochs}  rollout return {msg.true_return_mean:8.1f} "
                  f"± {msg.true_return_std:6.1f}  learned {msg.learned_return_mean:9.2f}  "
                  f"gap {msg.gap_norm:9.3f}  steps {msg.env_steps}  {msg.wall_s:6.1f} s", flush=True)
        elif msg.phase != self._last_phase and msg.phase not in ("training", "rollouts", "update"):
            print(f"[irl] {msg.phase} (epoch {msg.epoch})", flush=True)
        self._last_phase = msg.phase

    def _on_weights(self, msg: Any) -> None:
        self.weights.append({"epoch": msg.epoch, "names": list(msg.feature_names), "weights": list(msg.weights)})

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10)


def run_pipeline(*, env_id: str, out: Path, seed: int, episodes: int, epochs: int, timesteps_per_epoch: int,
                 k: int, stop_rel_gap: float = 0.0, max_wall_s: float = 0.0, progress: bool = True,
                 state_topic: str = "", expert_timesteps: int | None = None) -> dict[str, Any]:
    """Runs the four stages; returns the summary (also written to ``out/summary.json``).

    ``state_topic``: the bag topic selector and irl learn from ('' = /sim/state; /joint_states for the
    robot's joint state of a MuJoCo task, whose reward is then a function of joint names).
    ``expert_timesteps``: budget of the expert trained when the task has no shipped one (None = the task
    table's, or the generic default).
    """
    out.mkdir(parents=True, exist_ok=True)
    logs = out / "logs"
    logs.mkdir(exist_ok=True)
    env = private_ros_env()
    started = time.perf_counter()
    timings: dict[str, float] = {}
    print(f"[pipeline] {env_id}: run folder {out}, ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}", flush=True)

    policy, sha = resolve_expert(env_id, out, seed=seed, progress=progress, expert_timesteps=expert_timesteps)
    bag = out / "bag"
    t0 = time.perf_counter()
    print(f"[pipeline] 1/4 recording {episodes} expert episodes with {policy}", flush=True)
    record_demonstrations(env_id=env_id, policy=policy, policy_sha256=sha, episodes=episodes, seed=seed, bag=bag,
                          env=env, log_dir=logs)
    timings["record_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    feature_json = out / "feature_set.json"
    topic_param = ["-p", f"state_topic:={state_topic}"] if state_topic else []  # rcl refuses an empty '-p x:='
    observed = task_settings(env_id).get("state_names", [])
    # a robot's joint state holds entries the env's observation leaves out (the absolute x): select without them
    entries_param = ["-p", "state_entries:=[" + ",".join(f"'{name}'" for name in observed) + "]"] \
        if state_topic and observed else []

    print("[pipeline] 2/4 selecting features", flush=True)
    selector = Stage("selector", [venv_bin("selector"), "--ros-args", "-p", f"bags:=['{bag}']",
                                  "-p", f"output_json:={feature_json}", "-p", f"k:={k}", "-p", f"seed:={seed}",
                                  "-p", f"env_id:={env_id}", *topic_param, *entries_param],
                     env=env, log_dir=logs)
    progress_listener = _Progress(env)
    progress_listener.start()
    try:
        deadline = time.monotonic() + 600
        while not feature_json.exists():
            if selector.process.poll() is not None:
                selector.check(selector.process.returncode or 1)
            if time.monotonic() > deadline:
                raise PipelineError(f"selector produced no feature set in 600 s; log: {selector.log_path}")
            time.sleep(0.2)
        timings["select_s"] = time.perf_counter() - t0
        from feature4irl_ros.core.feature_set import FeatureSet

        feature_set = FeatureSet.from_json(feature_json.read_text())
        print("[pipeline]     chosen: " + ", ".join(
            f"{name} (F={score:.1f})" for name, score in zip(feature_set.readable_names, feature_set.selected_scores,
                                                            strict=True)), flush=True)

        t0 = time.perf_counter()
        irl_dir = out / "irl"
        print(f"[pipeline] 3/4 MaxEnt IRL: {epochs} epochs x {timesteps_per_epoch} steps", flush=True)
        irl = Stage("irl", [venv_bin("irl"), "--ros-args", "-p", f"bags:=['{bag}']", "-p", f"run_dir:={irl_dir}",
                            "-p", f"epochs:={epochs}", "-p", f"timesteps_per_epoch:={timesteps_per_epoch}",
                            "-p", f"seed:={seed}", "-p", f"stop_rel_gap:={float(stop_rel_gap)}",
                            "-p", f"max_wall_s:={float(max_wall_s)}", "-p", "exit_when_done:=true",
                            "-p", f"env_id:={env_id}", *topic_param],
                   env=env, log_dir=logs)
        try:
            irl.check(irl.wait(timeout=3600))
        finally:
            irl.interrupt()
        timings["irl_s"] = time.perf_counter() - t0
    finally:
        selector.interrupt()
        progress_listener.stop()

    print("[pipeline] 4/4 evaluating the learned policy on the true reward", flush=True)
    t0 = time.perf_counter()
    from feature4irl_ros.cli.report import evaluate_run

    summary = evaluate_run(env_id=env_id, run_dir=out, bag=bag, feature_set=feature_set, irl_dir=irl_dir)
    timings["evaluate_s"] = time.perf_counter() - t0
    timings["total_s"] = time.perf_counter() - started
    summary.update({"env_id": env_id, "seed": seed, "episodes": episodes, "epochs": epochs,
                    "timesteps_per_epoch": timesteps_per_epoch, "timings": timings,
                    "progress": progress_listener.statuses, "weights": progress_listener.weights})
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
    return summary


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("pipeline", help="record, select, learn and evaluate on one task, end to end")
    parser.add_argument("--env", default="CartPole-v1", help="gymnasium id (default CartPole-v1)")
    parser.add_argument("--out", type=Path, default=None, help="run folder (default runs/<env>-<time>)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--episodes", type=int, default=None, help="expert episodes to record")
    parser.add_argument("--epochs", type=int, default=None, help="IRL epochs")
    parser.add_argument("--timesteps-per-epoch", type=int, default=None)
    parser.add_argument("--k", type=int, default=0, help="features to select (0 = automatic)")
    parser.add_argument("--stop-rel-gap", type=float, default=None,
                        help="stop IRL once ‖gap‖/‖μ_e‖ stays below this for 3 epochs (0 = off)")
    parser.add_argument("--max-irl-s", type=float, default=None, help="IRL wall-time budget in seconds (0 = none)")
    parser.add_argument("--state-topic", default="",
                        help="bag topic to learn from: '' = /sim/state (EnvState); /joint_states = the robot's "
                             "sensor_msgs/JointState of a MuJoCo task (features named by joint)")
    parser.add_argument("--expert-timesteps", type=int, default=None,
                        help="when the task has no shipped expert: training budget of the one trained here "
                             "(default: the task table's, or 100,000 for an id not in the table)")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    defaults = {**PIPELINE_DEFAULTS, **task_settings(args.env).get("pipeline", {})}

    def pick(name: str) -> Any:
        value = getattr(args, name)
        return defaults[name] if value is None else value

    out = args.out or work_dir() / "runs" / f"{args.env}-{time.strftime('%Y%m%d-%H%M%S')}"
    try:
        summary = run_pipeline(env_id=args.env, out=out, seed=args.seed, episodes=int(pick("episodes")),
                               epochs=int(pick("epochs")), timesteps_per_epoch=int(pick("timesteps_per_epoch")),
                               k=args.k, stop_rel_gap=float(pick("stop_rel_gap")), max_wall_s=float(pick("max_irl_s")),
                               state_topic=args.state_topic, expert_timesteps=args.expert_timesteps)
    except PipelineError as error:
        print(f"[pipeline] FAILED: {error}", file=sys.stderr)
        return 1
    from feature4irl_ros.cli.report import print_summary

    print_summary(summary)
    return 0
