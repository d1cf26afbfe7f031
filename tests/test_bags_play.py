"""``feature4irl bag play`` into a subscriber in another process (real DDS), and ``bag info``."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

from feature4irl_ros.bags.reader import read_demonstrations
from feature4irl_ros.cli import main

REPO = Path(__file__).resolve().parent.parent
FIXTURE = REPO / "tests" / "data" / "fixture_bag"
RECORDED_S = 2.3375  # duration of the fixture bag (s)

# Subscribes RELIABLE + KEEP_ALL to {topic: [type, count]} and prints what arrived, in order, as JSON.
SUBSCRIBER = """
import json, sys, time
import rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
import feature4irl_msgs.msg as msgs

expected = json.loads(sys.argv[1])
rclpy.init()
node = rclpy.create_node("bag_play_test_subscriber")
qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE)
got = {topic: [] for topic in expected}

def summary(m):
    if hasattr(m, "observation"):
        return [m.episode, m.step, list(m.observation), list(m.action)]
    if hasattr(m, "data"):
        return [m.episode, m.step, list(m.data)]
    return [m.episode, m.length, m.true_return]

for topic, (msgtype, _) in expected.items():
    cls = getattr(msgs, msgtype.rsplit("/", 1)[1])
    node.create_subscription(cls, topic, lambda m, t=topic: got[t].append(summary(m)), qos)
print("ready", flush=True)
deadline = time.monotonic() + 30
while any(len(got[t]) < n for t, (_, n) in expected.items()) and time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.05)
time.sleep(0.2)
rclpy.spin_once(node, timeout_sec=0.05)  # anything beyond the expected count would show up here
print(json.dumps(got), flush=True)
node.destroy_node()
rclpy.try_shutdown()
"""


def run_play(expected: dict[str, list], *play_args: str) -> tuple[dict[str, list], float]:
    sub = subprocess.Popen([sys.executable, "-c", SUBSCRIBER, json.dumps(expected)], stdout=subprocess.PIPE,
                           text=True, cwd=REPO)
    assert sub.stdout is not None
    assert sub.stdout.readline().strip() == "ready"
    play = subprocess.run([sys.executable, "-m", "feature4irl_ros.cli", "bag", "play", str(FIXTURE),
                           "--wait-subscribers", "1", *play_args], capture_output=True, text=True, timeout=60,
                          cwd=REPO)
    assert play.returncode == 0, play.stderr
    out, _ = sub.communicate(timeout=60)
    match = re.search(r"published (\d+) messages in ([\d.]+) s", play.stdout)
    assert match, play.stdout
    assert int(match.group(1)) == sum(n for _, n in expected.values())
    return json.loads(out.strip().splitlines()[-1]), float(match.group(2))


def test_play_rate_0_delivers_every_message_in_order_fast() -> None:
    demos = read_demonstrations(FIXTURE)
    n_states, n_actions = demos.total_states, sum(e.length - 1 for e in demos)
    expected = {"/sim/state": ["feature4irl_msgs/msg/EnvState", n_states],
                "/sim/action": ["feature4irl_msgs/msg/Action", n_actions],
                "/demo/episode": ["feature4irl_msgs/msg/EpisodeSummary", 3]}
    got, elapsed = run_play(expected, "--rate", "0")
    assert {t: len(v) for t, v in got.items()} == {t: n for t, (_, n) in expected.items()}
    states = got["/sim/state"]
    np.testing.assert_array_equal(np.array([s[2] for s in states]), demos.states)
    assert [(s[0], s[1]) for s in states] == [(i, k) for i, e in enumerate(demos) for k in range(e.length)]
    actions = np.array([a[2] for a in got["/sim/action"]])
    np.testing.assert_array_equal(actions, np.concatenate([e.actions for e in demos]))
    assert [(s[0], s[1]) for s in got["/demo/episode"]] == [(i, e.length - 1) for i, e in enumerate(demos)]
    assert elapsed < RECORDED_S / 2  # includes waiting for the acknowledgements


def test_play_keeps_recorded_timing_with_rate_topics_and_remap() -> None:
    n_states = read_demonstrations(FIXTURE).total_states
    expected = {"/replay/state": ["feature4irl_msgs/msg/EnvState", n_states]}
    got, elapsed = run_play(expected, "--rate", "4", "--topics", "/sim/state", "--remap", "/sim/state:=/replay/state")
    assert len(got["/replay/state"]) == n_states
    assert [s[1] for s in got["/replay/state"][:3]] == [0, 1, 2]
    assert RECORDED_S / 4 * 0.9 <= elapsed <= RECORDED_S / 4 + 1.0


def test_bag_info_json_and_text(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["bag", "info", str(FIXTURE), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["message_count"] == 94 and not info["damaged"]
    assert {t["topic"]: t["count"] for t in info["topics"]} == {"/sim/state": 47, "/sim/action": 44,
                                                                "/demo/episode": 3}
    assert info["episodes"]["count"] == 3 and info["episodes"]["lengths"] == [18, 14, 12]
    assert info["episodes"]["return_stats"] == {"min": 12.0, "mean": 44 / 3, "max": 18.0}
    assert info["custom_data"]["env_id"] == "CartPole-v1" and abs(info["duration_s"] - RECORDED_S) < 1e-6
    assert main(["bag", "info", str(FIXTURE)]) == 0
    text = capsys.readouterr().out
    assert "status:       complete" in text and "/sim/state" in text and "12 / 14.6667 / 18" in text
    assert main(["bag", "info", "/no/such/bag"]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_play_loop_in_process_repeats_the_bag(rclpy_context) -> None:  # type: ignore[no-untyped-def]
    import threading

    import rclpy
    from feature4irl_msgs.msg import EpisodeSummary
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from feature4irl_ros.bags.play import play_bag

    node = rclpy.create_node("loop_listener", context=rclpy_context)
    got: list[int] = []
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(EpisodeSummary, "/loop/episode", lambda m: got.append(m.episode), qos)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        stats = play_bag(FIXTURE, rate=0, loop=True, max_loops=2, topics=["/demo/episode"],
                         remap={"/demo/episode": "/loop/episode"}, wait_subscribers=1, context=rclpy_context,
                         log=lambda _: None)
        for _ in range(100):
            if len(got) >= 6:
                break
            threading.Event().wait(0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
    assert stats.loops == 2 and stats.published == 6 and stats.counts == {"/loop/episode": 6}
    assert got == [0, 1, 2, 0, 1, 2]
