"""The four nodes as separate processes on this run's isolated ROS domain, with a tiny budget."""

from __future__ import annotations

import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from helpers.processes import start_node, train_tiny_cartpole_policy
from helpers.processes import stop as _stop

from feature4irl_ros.core.experts import sha256_of

# one worker runs the whole module under pytest-xdist: its module-scoped fixtures are built once
pytestmark = pytest.mark.xdist_group("test_graph_integration")

N_EPISODES = 4
EPOCHS = 2


def _start(name: str, *params: str, log_dir: Path) -> tuple[subprocess.Popen[bytes], Path]:
    log = log_dir / f"{name}.log"
    return start_node(name, params, log), log


@pytest.fixture(scope="module")
def tiny_policy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real (barely trained) PPO CartPole policy: episodes of a few dozen steps."""
    return train_tiny_cartpole_policy(tmp_path_factory.mktemp("policy") / "policy.zip")


class _Listener:
    """Counts /sim/state and /sim/action, keeps RewardWeights, in this test process."""

    def __init__(self, context: Any) -> None:
        import rclpy
        from feature4irl_msgs.msg import Action, EnvState, IrlStatus, RewardWeights
        from rclpy.executors import SingleThreadedExecutor

        from feature4irl_ros.nodes.qos import ACTION_QOS, LATCHED_QOS, STATE_QOS, STATUS_QOS

        self.node = rclpy.create_node("integration_listener", context=context)
        self.states: list[tuple[int, int]] = []
        self.actions = 0
        self.weights: list[Any] = []
        self.learned_rewards: list[Any] = []
        self.statuses: list[Any] = []
        self.node.create_subscription(EnvState, "/sim/state", lambda m: self.states.append((m.episode, m.step)),
                                      STATE_QOS)
        self.node.create_subscription(Action, "/sim/action", self._on_action, ACTION_QOS)
        self.node.create_subscription(RewardWeights, "/irl/reward_weights", self.weights.append, LATCHED_QOS)
        self.node.create_subscription(RewardWeights, "/irl/learned_reward", self.learned_rewards.append, LATCHED_QOS)
        self.node.create_subscription(IrlStatus, "/irl/status", self.statuses.append, STATUS_QOS)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)

    def _on_action(self, _msg: Any) -> None:
        self.actions += 1

    def spin_until(self, condition: Any, timeout: float, processes: list[subprocess.Popen[bytes]] = ()) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return bool(condition())


@pytest.mark.slow
def test_four_nodes_record_select_learn(tmp_path: Path, tiny_policy: Path, rclpy_context: Any) -> None:
    import rclpy
    from feature4irl_msgs.msg import FeatureSet as FeatureSetMsg
    from rclpy.executors import SingleThreadedExecutor

    from feature4irl_ros.bags.reader import read_demonstrations
    from feature4irl_ros.core.checkpoint import RunDirectory
    from feature4irl_ros.nodes.qos import LATCHED_QOS

    listener = _Listener(rclpy_context)
    bag = tmp_path / "bag"
    expert, expert_log = _start("expert", f"policy:={tiny_policy}", f"policy_sha256:={sha256_of(tiny_policy)}",
                                f"n_episodes:={N_EPISODES}", f"bag_path:={bag}", log_dir=tmp_path)
    # The tiny policy's episodes take well under a second: the listener must have discovered the expert's
    # Action publisher before the simulator starts the lockstep, or it would miss the actions (VOLATILE).
    assert listener.spin_until(lambda: listener.node.count_publishers("/sim/action") >= 1, 60), \
        expert_log.read_text()
    listener.spin_until(lambda: False, 0.5)
    # ... and the simulator's state publisher: it holds its first state until both the expert and this
    # listener subscribe (wait_for_subscribers), so the listener sees every state
    sim, sim_log = _start("simulator", "env_id:=CartPole-v1", "seed:=3", "wait_for_subscribers:=2",
                          log_dir=tmp_path)
    try:
        assert expert.wait(timeout=120) == 0, expert_log.read_text()
        listener.spin_until(lambda: False, 1.0)  # drain what is still in flight
    finally:
        sim_rc = _stop(sim)
        _stop(expert)
    assert sim_rc == 0, sim_log.read_text()
    assert (bag / "metadata.yaml").is_file(), "bag not finalised"
    demos = read_demonstrations(bag)
    assert len(demos) == N_EPISODES
    steps = int(sum(ep.length - 1 for ep in demos))
    # every state of every recorded episode crossed DDS exactly once, and one action per step
    recorded = {(ep.metadata["episode"], t) for ep in demos for t in range(ep.length)}
    assert recorded <= set(listener.states)
    assert listener.actions >= steps

    feature_json = tmp_path / "feature_set.json"
    selector, selector_log = _start("selector", f"bags:=['{bag}']", f"output_json:={feature_json}", "k:=3",
                                    log_dir=tmp_path)
    irl = None
    try:
        assert listener.spin_until(feature_json.exists, 120), selector_log.read_text()
        # a subscriber created after the selector published still receives the latched FeatureSet
        late: list[Any] = []
        late_node = rclpy.create_node("late_subscriber", context=rclpy_context)
        late_node.create_subscription(FeatureSetMsg, "/irl/feature_set", late.append, LATCHED_QOS)
        executor = SingleThreadedExecutor(context=rclpy_context)
        executor.add_node(late_node)
        deadline = time.monotonic() + 30
        while not late and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        assert late, "late subscriber got no FeatureSet"
        feature_names = list(late[0].feature_names)
        assert len(feature_names) == 3

        irl, irl_log = _start("irl", f"bags:=['{bag}']", f"run_dir:={tmp_path / 'irl'}", f"epochs:={EPOCHS}",
                              "timesteps_per_epoch:=256", "num_rollouts:=2", "exit_when_done:=true",
                              log_dir=tmp_path)
        assert listener.spin_until(lambda: irl.poll() is not None, 240), irl_log.read_text()
        assert irl.returncode == 0, irl_log.read_text()
        listener.spin_until(lambda: len(listener.weights) >= EPOCHS, 10)
        assert [w.epoch for w in listener.weights] == list(range(1, EPOCHS + 1))
        # the FeatureSet's names, in order, plus the constant feature the IRL loop adds by default
        assert all(list(w.feature_names) == [*feature_names, "1"] for w in listener.weights)
        assert all(w.feature_set_id == late[0].id for w in listener.weights)
        # once the run ends, the reward it hands on (CartPole-v1: best_gap): θ before the best-gap epoch's update
        listener.spin_until(lambda: bool(listener.learned_rewards), 10)
        assert len(listener.learned_rewards) == 1, irl_log.read_text()
        history = RunDirectory(tmp_path / "irl").load().state["history"]
        best = min(history, key=lambda h: h["gap_norm"])
        handed_on = listener.learned_rewards[0]
        assert handed_on.epoch == best["epoch"]
        np.testing.assert_allclose(handed_on.weights, best["theta_before"])
        assert handed_on.reward_scale == pytest.approx(best["reward_scale"])
        assert list(handed_on.feature_names) == [*feature_names, "1"]
        # the status reports the demonstrations' mean true return once the bag is read
        epoch_statuses = [m for m in listener.statuses if m.phase == "epoch_done"]
        assert epoch_statuses, [m.phase for m in listener.statuses]
        expected = float(np.mean(demos.true_returns()))
        assert all(m.expert_return_mean == pytest.approx(expected) for m in epoch_statuses)
        executor.shutdown()
        late_node.destroy_node()
    finally:
        assert _stop(selector) == 0, selector_log.read_text()
        if irl is not None:
            _stop(irl)
    assert (tmp_path / "irl" / "latest").exists()


@pytest.mark.slow
def test_irl_node_stops_on_sigint_and_resumes_from_its_checkpoints(tmp_path: Path) -> None:
    from feature4irl_ros.core.baselines import baseline_feature_set
    from feature4irl_ros.locate import shipped_dir

    feature_json = tmp_path / "features.json"
    feature_json.write_text(baseline_feature_set("hand-picked", "CartPole-v1").to_json())
    run_dir = tmp_path / "irl"
    params = (f"bags:=['{shipped_dir() / 'CartPole-v1'}']", f"feature_set_json:={feature_json}", f"run_dir:={run_dir}",
              "timesteps_per_epoch:=1024", "num_rollouts:=2", "exit_when_done:=true")
    irl, log = _start("irl", *params, "epochs:=50", log_dir=tmp_path)
    try:
        deadline = time.monotonic() + 180
        while not (run_dir / "epoch_0001" / "state.json").exists() and time.monotonic() < deadline:
            assert irl.poll() is None, log.read_text()
            time.sleep(0.2)
        assert (run_dir / "epoch_0001").exists(), log.read_text()
    finally:
        rc = _stop(irl, timeout=90)
    assert rc == 0, log.read_text()
    done = sorted(p.name for p in run_dir.glob("epoch_*"))
    assert done and len(done) < 50
    (tmp_path / "restart").mkdir()
    resumed, log2 = _start("irl", *params, f"epochs:={len(done) + 1}", log_dir=tmp_path / "restart")
    assert resumed.wait(timeout=240) == 0, log2.read_text()
    text = log2.read_text()
    assert f"from epoch {len(done)}" in text, text
    assert sorted(p.name for p in run_dir.glob("epoch_*"))[-1] == f"epoch_{len(done) + 1:04d}"
