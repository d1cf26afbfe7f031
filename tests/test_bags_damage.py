"""Damaged bags and bad input: killed recorders, cut files, and every error the reader must explain."""

from __future__ import annotations

import shutil
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from feature4irl_ros.bags.errors import BagDamageWarning, BagError
from feature4irl_ros.bags.reader import read_demonstrations
from feature4irl_ros.bags.source import read_mcap
from feature4irl_ros.bags.writer import BagWriter, EnvStateRecorder

REPO = Path(__file__).resolve().parent.parent
STEPS = 10  # actions per episode of the recorder below

# A recorder that writes 11-state episodes forever, flushing every 50 ms, and prints how many episodes
# are durable on disk (completed and flushed) whenever that number grows.
RECORDER = f"""
import sys, time
from feature4irl_ros.bags.writer import BagWriter, EnvStateRecorder
writer = BagWriter(sys.argv[1], custom_data={{"env_id": "Toy-v0", "seed": "3"}}, flush_every_s=0.05)
rec = EnvStateRecorder(writer, env_id="Toy-v0")
t, episode, ends, reported = 1_000_000_000, 0, [], 0
try:
    with writer, writer.stop_on_signals():
        while True:
            for step in range({STEPS} + 1):
                rec.state(t, episode=episode, step=step, observation=[float(episode), float(step), 0.5],
                          action=[float(step)] if step else [], reward=1.0 if step else 0.0, reset_seed=episode,
                          truncated=step == {STEPS})
                if step < {STEPS}:
                    rec.action(t + 1, episode=episode, step=step, data=[float(step + 1)])
                t += 1_000_000
                time.sleep(0.0002)
            rec.episode_end(t, episode=episode, length={STEPS}, true_return={STEPS}.0, reset_seed=episode,
                            terminated=False, truncated=True)
            ends.append(writer.message_count)
            durable = sum(1 for e in ends if e <= writer.flushed_messages)
            if durable > reported:
                reported = durable
                print("durable", durable, flush=True)
            episode += 1
except KeyboardInterrupt:
    print("stopped", flush=True)
"""


def start_recorder(bag: Path) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-c", RECORDER, str(bag)], stdout=subprocess.PIPE, text=True,
                            cwd=REPO)


def wait_durable(proc: subprocess.Popen[str], at_least: int) -> int:
    assert proc.stdout is not None
    for line in proc.stdout:
        if line.startswith("durable") and int(line.split()[1]) >= at_least:
            return int(line.split()[1])
    raise AssertionError(f"recorder ended early with code {proc.wait()}")


def check_recorded_episodes(demos_episodes: tuple) -> None:
    for i, episode in enumerate(demos_episodes):
        assert episode.metadata["episode"] == i
        np.testing.assert_array_equal(episode.states[:, 0], np.full(STEPS + 1, float(i)))
        np.testing.assert_array_equal(episode.states[:, 1], np.arange(STEPS + 1))
        np.testing.assert_array_equal(episode.actions[:, 0], np.arange(1, STEPS + 1))
        assert episode.truncated and not episode.terminated


def test_sigkill_recorder_recovers_flushed_episodes_and_reports_the_loss(tmp_path: Path) -> None:
    bag = tmp_path / "killed"
    proc = start_recorder(bag)
    durable = wait_durable(proc, 4)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    assert not (bag / "metadata.yaml").exists()
    with pytest.warns(BagDamageWarning, match="damaged") as caught:
        demos = read_demonstrations(bag)
    assert len(demos) >= durable
    check_recorded_episodes(demos.episodes)
    report = demos.metadata["damage"][0]
    assert any("no metadata.yaml" in p for p in report["problems"])
    assert report["episodes_read"] == len(demos) and report["messages_read"] > 0
    assert "messages read" in str(caught[0].message) or "read" in str(caught[0].message)
    assert demos.metadata["custom_data"][0]["seed"] == "3"  # custom_data survives: written up front
    with pytest.raises(BagError, match=r"damaged.*on_damage=.warn."):
        read_demonstrations(bag, on_damage="raise")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_stopped_recorder_leaves_a_complete_bag(tmp_path: Path, signum: int) -> None:
    bag = tmp_path / "stopped"
    proc = start_recorder(bag)
    durable = wait_durable(proc, 3)
    proc.send_signal(signum)
    out, _ = proc.communicate(timeout=20)
    assert "stopped" in out and proc.returncode == 0
    assert (bag / "metadata.yaml").is_file()
    contents = read_mcap(bag / "stopped.mcap")
    assert contents.complete and not contents.damage
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        demos = read_demonstrations(bag)
    assert len(demos) >= durable and demos.metadata["damage"] == []
    check_recorded_episodes(demos.episodes)


def chunked_bag(path: Path, n_episodes: int = 6) -> Path:
    """A bag with one chunk per episode (explicit flushes)."""
    with BagWriter(path, flush_every_s=0) as writer:
        rec = EnvStateRecorder(writer, env_id="Toy-v0")
        for ep in range(n_episodes):
            for step in range(STEPS + 1):
                rec.state(ep * 100 + step, episode=ep, step=step, observation=[float(ep), float(step), 0.5],
                          action=[float(step)] if step else [], reward=1.0 if step else 0.0,
                          truncated=step == STEPS)
            writer.flush()
    return path / f"{path.name}.mcap"


def test_truncated_mcap_is_read_up_to_the_cut_with_a_warning(tmp_path: Path) -> None:
    mcap = chunked_bag(tmp_path / "bag")
    data = mcap.read_bytes()
    with open(mcap, "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None and len(summary.chunk_indexes) == 6
    fourth = summary.chunk_indexes[3]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: fourth.chunk_start_offset + fourth.chunk_length // 2])  # halfway into chunk 4
    with pytest.warns(BagDamageWarning, match=r"file ends inside a chunk record"):
        demos = read_demonstrations(cut)
    assert len(demos) == 3
    check_recorded_episodes(demos.episodes)
    assert demos.metadata["damage"][0]["unreadable_bytes"] > 0
    with pytest.raises(BagError, match="damaged"):
        read_demonstrations(cut, on_damage="raise")


def test_mcap_cut_before_its_first_chunk_is_a_clear_error(tmp_path: Path) -> None:
    data = chunked_bag(tmp_path / "bag").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:150])
    with pytest.raises(BagError, match=r"cut\.mcap.*(no readable message|no complete episode)"):
        read_demonstrations(cut)
    cut.write_bytes(b"")
    with pytest.raises(BagError, match="empty"):
        read_demonstrations(cut)
    for junk in (b"hello world, not mcap", b"\x89MC"):
        cut.write_bytes(junk)
        with pytest.raises(BagError, match="not an MCAP file"):
            read_demonstrations(cut)


def test_missing_path(tmp_path: Path) -> None:
    with pytest.raises(BagError, match=r"nothere does not exist.*bag directory"):
        read_demonstrations(tmp_path / "nothere")


def test_folder_that_is_not_a_bag(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(BagError, match=r"is not a bag.*notes\.txt"):
        read_demonstrations(tmp_path)


def test_state_topic_not_in_bag_lists_the_topics(tmp_path: Path) -> None:
    chunked_bag(tmp_path / "bag", 1)
    with pytest.raises(BagError, match=r"/robot/state is not in .*/sim/state \[feature4irl_msgs/msg/EnvState"):
        read_demonstrations(tmp_path / "bag", state_topic="/robot/state")


def test_unknown_message_types(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "x", flush_every_s=0) as writer, pytest.raises(BagError, match="unknown message type"):
        writer.add_topic("/a", "NoSuchMsg")
    with BagWriter(tmp_path / "y", flush_every_s=0) as writer, pytest.raises(BagError, match="unknown message type"):
        writer.add_topic("/a", "my_msgs/msg/Nope")
    # A bag (written with rosbags directly) whose state topic has a type the reader cannot use.
    own = get_typestore(Stores.ROS2_JAZZY)  # a private store: the custom type stays out of the shared one
    own.register(get_types_from_msg("float64 a\nstring b", "my_msgs/msg/Thing"))
    with Writer(tmp_path / "z", version=9, storage_plugin=StoragePlugin.MCAP) as raw:
        conn = raw.add_connection("/thing", "my_msgs/msg/Thing", typestore=own)
        raw.write(conn, 1, own.serialize_cdr(own.types["my_msgs/msg/Thing"](a=1.0, b="q"), "my_msgs/msg/Thing"))
    with pytest.raises(BagError, match=r"/thing has message type my_msgs/msg/Thing.*supported types"):
        read_demonstrations(tmp_path / "z", state_topic="/thing")


def test_bag_without_a_complete_episode(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "bag", flush_every_s=0) as writer:
        rec = EnvStateRecorder(writer, env_id="Toy-v0")
        for step in range(5):  # never terminated/truncated, no EpisodeSummary
            rec.state(step, episode=0, step=step, observation=[1.0, 2.0], action=[0.0] if step else [])
    with pytest.raises(BagError, match=r"no complete episode.*episode 0: no final state"):
        read_demonstrations(tmp_path / "bag")


def test_state_vectors_of_varying_size(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "bag", flush_every_s=0) as writer:
        rec = EnvStateRecorder(writer, env_id="Toy-v0")
        rec.state(0, episode=0, step=0, observation=[1.0, 2.0])
        rec.state(1, episode=0, step=1, observation=[1.0, 2.0, 3.0], action=[1.0], truncated=True)
    with pytest.raises(BagError, match=r"/sim/state vary in size \[2, 3\].*episode 0 step 1"):
        read_demonstrations(tmp_path / "bag")


def test_bags_of_different_tasks_do_not_combine(tmp_path: Path) -> None:
    chunked_bag(tmp_path / "a", 1)
    shutil.copytree(tmp_path / "a", tmp_path / "b")
    assert len(read_demonstrations([tmp_path / "a", tmp_path / "b"])) == 2
    with BagWriter(tmp_path / "c", flush_every_s=0) as writer:
        rec = EnvStateRecorder(writer, env_id="Other-v0")
        rec.state(0, episode=0, step=0, observation=[1.0, 2.0, 3.0])
        rec.state(1, episode=0, step=1, observation=[1.0, 2.0, 3.0], action=[1.0], terminated=True)
    with pytest.raises(BagError, match="different tasks"):
        read_demonstrations([tmp_path / "a", tmp_path / "c"])


def test_writer_refuses_to_overwrite_and_writes_after_close(tmp_path: Path) -> None:
    writer = BagWriter(tmp_path / "bag", flush_every_s=0)
    writer.add_topic("/sim/state", "EnvState")
    writer.close()
    writer.close()  # idempotent
    with pytest.raises(BagError, match="is closed"):
        writer.write_cdr("/sim/state", b"\x00\x01\x00\x00", 0)
    with pytest.raises(BagError, match="exists already"):
        BagWriter(tmp_path / "bag")
    with BagWriter(tmp_path / "bag2", flush_every_s=0) as other, pytest.raises(BagError, match="add_topic"):
        other.write_cdr("/nope", b"", 0)


def test_flush_hands_written_messages_to_the_os_before_close(tmp_path: Path) -> None:
    """The storage seam: nothing but custom_data is on disk before a flush, every message after it."""
    writer = BagWriter(tmp_path / "bag", custom_data={"env_id": "Toy-v0"}, flush_every_s=0)
    rec = EnvStateRecorder(writer, env_id="Toy-v0")
    for step in range(STEPS + 1):
        rec.state(step, episode=0, step=step, observation=[0.0, float(step), 0.5], action=[float(step)] if step else [],
                  reward=1.0 if step else 0.0, truncated=step == STEPS)
    live = tmp_path / "bag" / "bag.mcap"
    snapshot = tmp_path / "snapshot.mcap"
    shutil.copy(live, snapshot)
    with pytest.raises(BagError, match="no readable message"):
        read_demonstrations(snapshot)
    assert read_mcap(snapshot).metadata["feature4irl"]["env_id"] == "Toy-v0"  # custom_data written up front
    writer.flush()
    assert writer.flushed_messages == STEPS + 1
    shutil.copy(live, snapshot)
    with pytest.warns(BagDamageWarning, match="no footer"):
        demos = read_demonstrations(snapshot)
    assert len(demos) == 1 and demos.metadata["custom_data"][0]["env_id"] == "Toy-v0"
    writer.close()
