"""ROS conventions of the nodes: relative topic names under ``__ns``, parameter services during work."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pytest
from helpers.processes import start_node, stop, train_tiny_cartpole_policy

from feature4irl_ros.locate import shipped_dir

# one worker runs the whole module under pytest-xdist: its module-scoped fixtures are built once
pytestmark = pytest.mark.xdist_group("test_nodes_namespaces")

EPISODES = 6


@pytest.fixture(scope="module")
def tiny_policy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return train_tiny_cartpole_policy(tmp_path_factory.mktemp("policy") / "policy.zip")


@pytest.mark.slow
def test_two_namespaced_graphs_on_one_domain_do_not_cross(tmp_path: Path, tiny_policy: Path,
                                                          rclpy_context: Any) -> None:
    """simulator+expert under /robot1 and under /robot2 at once: each bag holds only its simulator's episodes."""
    import rclpy

    from feature4irl_ros.bags.reader import read_demonstrations

    seeds = {"robot1": 100, "robot2": 200}
    processes = []
    for robot, seed in seeds.items():
        (tmp_path / robot).mkdir()
        ns = [f"__ns:=/{robot}"]
        processes.append(start_node("simulator", [f"seed:={seed}"], tmp_path / robot / "simulator.log", ns))
        processes.append(start_node("expert", [f"policy:={tiny_policy}", f"n_episodes:={EPISODES}",
                                               f"bag_path:={tmp_path / robot / 'bag'}"],
                                    tmp_path / robot / "expert.log", ns))
    node = rclpy.create_node("namespace_probe", context=rclpy_context)
    try:
        deadline = time.monotonic() + 120
        while any(p.poll() is None for p in processes[1::2]) and time.monotonic() < deadline:
            time.sleep(0.2)
            if node.count_publishers("/robot1/sim/state") and node.count_publishers("/robot2/sim/state"):
                # both graphs are up; none of their nodes uses the root-namespace names (a process
                # outside this test on the domain would be the leak guard's finding, not this test's)
                root_endpoints = [f"{e.node_namespace}/{e.node_name}" for e in
                                  (*node.get_publishers_info_by_topic("/sim/state"),
                                   *node.get_subscriptions_info_by_topic("/sim/action"))]
                assert not [e for e in root_endpoints if e.startswith(tuple(f"/{r}/" for r in seeds))], \
                    root_endpoints
        expert_codes = [p.wait(timeout=10) for p in processes[1::2]]
    finally:
        codes = [stop(p) for p in processes]
        node.destroy_node()
    logs = {robot: (tmp_path / robot / "simulator.log").read_text() + (tmp_path / robot / "expert.log").read_text()
            for robot in seeds}
    assert expert_codes == [0, 0] and codes == [0, 0, 0, 0], logs
    for robot, seed in seeds.items():
        demos = read_demonstrations(tmp_path / robot / "bag")
        # episode i of this robot's simulator has reset seed seed + i: no state of the other graph got in
        assert [ep.metadata["reset_seed"] for ep in demos] == [seed + i for i in range(EPISODES)], logs[robot]
        assert " 0 rejected actions" in logs[robot], logs[robot]
        assert f"/{robot}/sim/state" in logs[robot]


def _ask_while_selecting(tmp_path: Path, rclpy_context: Any) -> tuple[bool, float]:
    """One selector run with a parameter request sent once it starts selecting: whether the answer came
    before the selection's result, and its latency in s (its other checks are asserted here)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient

    tmp_path.mkdir(parents=True, exist_ok=True)
    out, log = tmp_path / "fs.json", tmp_path / "selector.log"
    bag = shipped_dir() / "HalfCheetah-v5"
    # degree 3 on HalfCheetah's 17 states: 1,139 candidates, 4.5 s of selection on this 2-core VM (degree 4
    # on Acrobot took 0.4 s: too short beside a first service reply's latency on a fast CI machine)
    selector = start_node("selector", [f"bags:=['{bag}']", "degree:=3", "k_rule:=cv",
                                       f"output_json:={out}"], log)
    node = rclpy.create_node("parameter_probe", context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    try:
        client = AsyncParameterClient(node, "selector")
        assert client.wait_for_services(timeout_sec=60), log.read_text()
        deadline = time.monotonic() + 60
        while "selecting features" not in log.read_text() and time.monotonic() < deadline:
            assert selector.poll() is None, log.read_text()
            time.sleep(0.05)
        asked = time.monotonic()
        future = client.get_parameters(["degree", "bags"])
        executor.spin_until_future_complete(future, timeout_sec=10)
        latency = time.monotonic() - asked
        answered_before_result = not out.exists()
        assert future.done(), log.read_text()
        values = [parameter_value_to_python(v) for v in future.result().values]
        deadline = time.monotonic() + 120
        while not out.exists() and selector.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
    finally:
        rc = stop(selector)
        executor.shutdown()
        node.destroy_node()
    assert rc == 0, log.read_text()
    assert values == [3, [str(bag)]]
    assert out.exists(), log.read_text()
    return answered_before_result, latency


@pytest.mark.slow
def test_selector_answers_parameter_requests_while_it_selects(tmp_path: Path, rclpy_context: Any) -> None:
    # The selection takes seconds and a reply about 0.1 s here; a retry absorbs one reply lost in DDS, while
    # a node that cannot answer while it selects misses all three tries.
    tries: list[tuple[bool, float]] = []
    for attempt in range(3):
        tries.append(_ask_while_selecting(tmp_path / f"try{attempt}", rclpy_context))
        if tries[-1][0]:
            break
    assert any(answered for answered, _ in tries), (
        f"the parameter service answered only after the selection, 3 times (answered, latency s): {tries}")
