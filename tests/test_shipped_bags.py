"""Integrity of the shipped experts and demonstration bags (bags/manifest.json is the reference)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from feature4irl_ros.core.experts import folder_checksums, sha256_of
from feature4irl_ros.core.tasks import make_env, shipped_tasks, task_settings
from feature4irl_ros.locate import shipped_dir

BAGS = shipped_dir()
SHIPPED = shipped_tasks()

MANIFEST = json.loads((BAGS / "manifest.json").read_text()) if (BAGS / "manifest.json").exists() else {}


def test_every_task_of_table_one_is_shipped() -> None:
    assert sorted(MANIFEST) == sorted(SHIPPED)


@pytest.mark.parametrize("env_id", sorted(SHIPPED))
def test_shipped_bag_matches_manifest(env_id: str) -> None:
    from feature4irl_ros.bags.reader import read_demonstrations

    entry = MANIFEST[env_id]
    bag = BAGS / env_id
    assert folder_checksums(bag) == entry["sha256"], f"{bag} changed since bags/manifest.json was written"
    assert entry["bytes"] <= 10_000_000
    demos = read_demonstrations(bag)
    assert len(demos) == SHIPPED[env_id] == entry["episodes"]
    states = demos.states
    env = make_env(env_id)
    try:
        assert states.shape[1] == env.observation_space.shape[0]
    finally:
        env.close()
    assert np.all(np.isfinite(states))
    assert int((demos.lengths - 1).sum()) == entry["steps"]
    returns = demos.true_returns()
    assert returns.min() == pytest.approx(entry["return_min"]) and returns.max() == pytest.approx(entry["return_max"])
    # initial states are random: the recorded reset seeds are distinct
    assert len({ep.metadata.get("reset_seed") for ep in demos}) == len(demos)


@pytest.mark.parametrize("env_id", sorted(SHIPPED))
def test_shipped_expert_meets_its_benchmark_and_checksum(env_id: str) -> None:
    stats = json.loads((BAGS / "experts" / env_id / "stats.json").read_text())
    threshold = task_settings(env_id)["expert"]["benchmark_min_mean"]
    assert stats["eval_episodes"] == 100 and stats["mean_return"] >= threshold
    for name, digest in stats["sha256"].items():
        assert sha256_of(Path(BAGS / "experts" / env_id / name)) == digest
    assert MANIFEST[env_id]["expert_sha256"] == stats["sha256"]["policy.zip"]


@pytest.mark.parametrize("env_id", sorted(SHIPPED))
def test_bag_info_prints_the_manifest_counts(env_id: str) -> None:
    import subprocess
    import sys

    cli = Path(sys.executable).parent / "feature4irl"
    out = subprocess.run([str(cli), "bag", "info", "--json", str(BAGS / env_id)], capture_output=True, text=True,
                         timeout=120, check=True).stdout
    episodes = json.loads(out)["episodes"]
    entry = MANIFEST[env_id]
    assert episodes["count"] == entry["episodes"]
    assert sum(episodes["lengths"]) == entry["steps"]
    assert episodes["return_stats"]["mean"] == pytest.approx(entry["return_mean"])


@pytest.mark.parametrize("env_id", sorted(SHIPPED))
def test_shipped_bag_was_recorded_reproducibly_with_the_shipped_expert(env_id: str) -> None:
    custom = MANIFEST[env_id]["custom_data"]
    assert custom["reproducible"] == "true"  # simulated stamps: regeneration gives the same bytes
    assert custom["policy"] == f"bags/experts/{env_id}/policy.zip"  # no machine-specific absolute path
    assert custom["policy_sha256"] == MANIFEST[env_id]["expert_sha256"]
    # nothing to unpickle beside the policy: normalisation statistics are JSON
    assert not list((BAGS / "experts" / env_id).glob("*.pkl"))


@pytest.mark.parametrize("env_id", sorted(SHIPPED))
def test_shipped_bag_file_order_is_canonical(env_id: str) -> None:
    """Each episode is states/actions in step order, then its summary (what makes regeneration byte-equal)."""
    from mcap.reader import make_reader

    with open(BAGS / env_id / f"{env_id}.mcap", "rb") as handle:
        order = [(channel.topic, message.log_time)
                 for _, channel, message in make_reader(handle).iter_messages(log_time_order=False)]
    summaries = [i for i, (topic, _) in enumerate(order) if topic == "/demo/episode"]
    assert len(summaries) == SHIPPED[env_id]
    joint_states = any(topic == "/joint_states" for topic, _ in order)  # MuJoCo tasks
    first_of_episode = "/joint_states" if joint_states else "/sim/state"
    for i in summaries:
        assert order[i - 1] == ("/sim/state", order[i][1])  # right after its episode's terminal state
        assert i + 1 == len(order) or order[i + 1][0] == first_of_episode
    if joint_states:  # each state's JointState (same stamp) right before it
        states = [i for i, (topic, _) in enumerate(order) if topic == "/sim/state"]
        assert all(order[i - 1] == ("/joint_states", order[i][1]) for i in states)
    times = [t for _, t in order]
    assert times == sorted(times)
