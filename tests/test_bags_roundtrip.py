"""Bag writing and reading: exact round trips, the vectorised CDR decoder against rosbags, and independent
reads with rosbags' Reader and the ``mcap`` library's ROS 2 decoder (the bags are standard MCAP with schemas)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from feature4irl_ros.bags.reader import read_demonstrations
from feature4irl_ros.bags.source import read_mcap
from feature4irl_ros.bags.writer import BagWriter, EnvStateRecorder, write_demonstrations
from feature4irl_ros.core.demos import Demonstrations, Episode
from feature4irl_ros.msgs.codec import CodecUnsupportedError, SequenceColumn, decode_columns, plan
from feature4irl_ros.msgs.typestore import type_name, typestore

FIXTURE = Path(__file__).resolve().parent / "data" / "fixture_bag"


def random_demos(seed: int, *, n: int = 7, d: int = 3, m: int = 2) -> Demonstrations:
    rng = np.random.default_rng(seed)
    episodes = []
    for i in range(n):
        t = int(rng.integers(1, 30))
        episodes.append(Episode(
            states=rng.normal(size=(t + 1, d)) * 10.0 ** rng.integers(-5, 5),
            actions=rng.normal(size=(t, m)),
            rewards=rng.normal(size=t),
            terminated=bool(i % 2), truncated=not bool(i % 2),
            metadata={"reset_seed": int(rng.integers(0, 2**40))},
        ))
    return Demonstrations(tuple(episodes), tuple(f"q{i}" for i in range(d)), "Toy-v0")


def assert_same_episodes(a: Demonstrations, b: Demonstrations) -> None:
    assert len(a) == len(b)
    for x, y in zip(a.episodes, b.episodes, strict=True):
        np.testing.assert_array_equal(x.states, y.states)
        if x.actions is None:
            assert y.actions is None
        else:
            assert y.actions is not None
            np.testing.assert_array_equal(x.actions, y.actions)
        if x.rewards is None:
            assert y.rewards is None
        else:
            assert y.rewards is not None
            np.testing.assert_array_equal(x.rewards, y.rewards)
        assert (x.terminated, x.truncated) == (y.terminated, y.truncated)


def test_round_trip_is_exact(tmp_path: Path) -> None:
    demos = random_demos(1)
    path = write_demonstrations(tmp_path / "bag", demos, env_id="Toy-v0",
                                custom_data={"policy_file": "expert.zip", "policy_sha256": "ab12", "seed": "1"})
    back = read_demonstrations(path)
    assert_same_episodes(demos, back)
    assert back.env_id == "Toy-v0"
    assert back.state_names == demos.state_names
    assert [e.metadata["reset_seed"] for e in back] == [e.metadata["reset_seed"] for e in demos]
    assert [e.metadata["episode"] for e in back] == list(range(len(demos)))
    custom = back.metadata["custom_data"][0]
    assert custom["policy_file"] == "expert.zip" and custom["policy_sha256"] == "ab12" and custom["seed"] == "1"
    assert custom["env_id"] == "Toy-v0" and "feature4irl_version" in custom
    assert back.metadata["damage"] == [] and back.metadata["dropped_episodes"] == []
    # Also readable as a bare .mcap (custom_data then comes from the file's own metadata record).
    bare = read_demonstrations(path / "bag.mcap")
    assert_same_episodes(demos, bare)
    assert bare.metadata["custom_data"][0]["policy_file"] == "expert.zip"


def test_unknown_rewards_and_actions_and_unflagged_episodes_round_trip(tmp_path: Path) -> None:
    rng = np.random.default_rng(2)
    demos = Demonstrations.from_arrays([rng.normal(size=(5, 2)), rng.normal(size=(3, 2))])  # no flags, no actions
    back = read_demonstrations(write_demonstrations(tmp_path / "bag", demos, env_id=""))
    assert_same_episodes(demos, back)  # EpisodeSummary marks the unflagged episodes complete


def test_several_bags_combine_in_order(tmp_path: Path) -> None:
    a, b = random_demos(3, n=2), random_demos(4, n=3)
    write_demonstrations(tmp_path / "a", a, env_id="Toy-v0")
    write_demonstrations(tmp_path / "b", b, env_id="Toy-v0")
    both = read_demonstrations([tmp_path / "a", tmp_path / "b"])
    assert_same_episodes(a.combine(b), both)
    assert both.metadata["bags"] == [str(tmp_path / "a"), str(tmp_path / "b")]


def env_state_dict(rng: np.random.Generator, step: int) -> dict:
    text = lambda: "".join(rng.choice(list("abc_-/ 0²·"), size=int(rng.integers(0, 9))))  # noqa: E731
    return {
        "stamp_ns": int(rng.integers(0, 2**31)) * 10**9 + int(rng.integers(0, 10**9)),
        "frame_id": text(), "env_id": text(),
        "episode": int(rng.integers(0, 2**32)), "step": step,
        "observation": rng.normal(size=int(rng.integers(1, 6))).tolist() if step >= 0 else [],
        "action": rng.normal(size=int(rng.integers(0, 3))).tolist(), "reward": float(rng.normal()),
        "learned_reward": float(rng.normal()), "feature_set_id": text(),
        "reset_seed": int(rng.integers(-2**62, 2**62)),
        "terminated": bool(rng.random() < 0.5), "truncated": bool(rng.random() < 0.5),
    }


def rosbags_env_state(v: dict) -> object:
    store = typestore()
    header = store.types["std_msgs/msg/Header"](
        stamp=store.types["builtin_interfaces/msg/Time"](sec=v["stamp_ns"] // 10**9, nanosec=v["stamp_ns"] % 10**9),
        frame_id=v["frame_id"])
    fields = {k: val for k, val in v.items() if k not in ("stamp_ns", "frame_id")}
    fields["observation"] = np.array(fields["observation"], dtype=np.float64)
    fields["action"] = np.array(fields["action"], dtype=np.float64)
    return store.types[type_name("EnvState")](header=header, **fields)


def joined(blobs: list[bytes]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    sizes = np.array([len(b) for b in blobs])
    return np.frombuffer(b"".join(blobs), dtype=np.uint8), np.concatenate([[0], np.cumsum(sizes)[:-1]]), sizes


def test_vectorised_decoder_matches_rosbags() -> None:
    rng = np.random.default_rng(6)
    store = typestore()
    values = []
    for i in range(200):
        v = env_state_dict(rng, i)
        v["observation"] = rng.normal(size=4).tolist()  # one state size, as in a real bag
        v["action"] = rng.normal(size=2).tolist() if i % 3 else []
        v["env_id"] = "Same-v0" if i % 7 else "Other-v1"
        values.append(v)
    blobs = [store.serialize_cdr(rosbags_env_state(v), type_name("EnvState")) for v in values]
    cols = decode_columns(type_name("EnvState"), *joined(blobs))
    assert cols["env_id"] == ("Other-v1", "Same-v0")
    assert set(cols["header.frame_id"]) == {v["frame_id"] for v in values}
    np.testing.assert_array_equal(cols["header.stamp.sec"], [v["stamp_ns"] // 10**9 for v in values])
    np.testing.assert_array_equal(cols["header.stamp.nanosec"], [v["stamp_ns"] % 10**9 for v in values])
    for name in ("episode", "step", "reward", "learned_reward", "reset_seed", "terminated", "truncated"):
        np.testing.assert_array_equal(cols[name], [v[name] for v in values], err_msg=name)
    assert isinstance(cols["observation"], SequenceColumn)
    np.testing.assert_array_equal(cols["observation"].values, [v["observation"] for v in values])
    np.testing.assert_array_equal(cols["action"].lengths, [len(v["action"]) for v in values])
    for i, v in enumerate(values):
        if v["action"]:
            np.testing.assert_array_equal(cols["action"].values[i], v["action"])


def test_decoder_layout_comes_from_the_msg_files() -> None:
    names = [step.name for step in plan(type_name("EnvState"))]
    assert names == ["header.stamp.sec", "header.stamp.nanosec", "header.frame_id", "env_id", "episode", "step",
                     "observation", "action", "reward", "learned_reward", "feature_set_id", "reset_seed",
                     "terminated", "truncated"]
    store = typestore()  # another message of the project decodes through the same table
    header = store.types["std_msgs/msg/Header"](
        stamp=store.types["builtin_interfaces/msg/Time"](sec=3, nanosec=4), frame_id="f")
    blobs = [store.serialize_cdr(store.types[type_name("Action")](header=header, episode=9, step=s,
                                                                  data=np.array([1.5, -s])), type_name("Action"))
             for s in range(5)]
    cols = decode_columns(type_name("Action"), *joined(blobs))
    np.testing.assert_array_equal(cols["step"], np.arange(5))
    np.testing.assert_array_equal(cols["data"].values, [[1.5, -s] for s in range(5)])
    with pytest.raises(CodecUnsupportedError, match="sequences/arrays of strings"):
        plan(type_name("FeatureSet"))  # string[] fields: rosbags' deserialiser reads those
    with pytest.raises(CodecUnsupportedError, match="outside message"):
        decode_columns(type_name("Action"), *joined([blobs[0][:-8]]))


def test_independent_mcap_reader_sees_the_same_messages(tmp_path: Path) -> None:
    demos = random_demos(7, n=4)
    path = write_demonstrations(tmp_path / "bag", demos, env_id="Toy-v0")
    states = []
    counts: dict[str, int] = {}
    with open(path / "bag.mcap", "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert {s.name for s in summary.schemas.values()} == {
            type_name("EnvState"), type_name("Action"), type_name("EpisodeSummary")}
        assert all(s.encoding == "ros2msg" for s in summary.schemas.values())
        assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
        assert all(c.compression == "zstd" for c in summary.chunk_indexes)
        for _schema, channel, _message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/sim/state":
                states.append(decoded)
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    n_states = demos.total_states
    n_actions = sum(len(e.actions) for e in demos)
    assert counts == {"/sim/state": n_states, "/sim/action": n_actions, "/demo/episode": len(demos)}
    assert summary.statistics.message_count == n_states + n_actions + len(demos)
    np.testing.assert_array_equal(np.array([s.observation for s in states]), demos.states)
    assert [s.step for s in states[:3]] == [0, 1, 2] and states[0].env_id == "Toy-v0"
    assert "rosbag2" in metadata  # rosbag2's own record: `ros2 bag info` reads the same bag


def test_writer_topics_types_and_messages(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "bag", custom_data={"env_id": "x"}) as writer:
        writer.add_topic("/js", "sensor_msgs/msg/JointState")
        writer.add_topic("/js", "sensor_msgs/msg/JointState")  # idempotent
        header = writer.message("std_msgs/msg/Header",
                                stamp=writer.message("builtin_interfaces/msg/Time", sec=1, nanosec=0), frame_id="")
        writer.write("/js", writer.message("sensor_msgs/msg/JointState", header=header, name=["a"],
                                           position=np.array([1.0]), velocity=np.array([2.0]),
                                           effort=np.array([], dtype=np.float64)), 10)
        recorder = EnvStateRecorder(writer, env_id="E-v0")
        recorder.state(11, episode=0, step=0, observation=[1.0, 2.0])
        assert writer.message_count == 2
    assert writer.closed
    contents = read_mcap(tmp_path / "bag" / "bag.mcap")
    assert contents.complete and not contents.damage
    assert sorted(topic for topic, _ in contents.channels.values()) == ["/demo/episode", "/js", "/sim/action",
                                                                        "/sim/state"]
    meta = (tmp_path / "bag" / "metadata.yaml").read_text()
    assert "version: 9" in meta and "storage_identifier: mcap" in meta and "env_id: x" in meta


def test_fixture_bag_reads_as_three_cartpole_episodes() -> None:
    demos = read_demonstrations(FIXTURE)
    assert demos.env_id == "CartPole-v1" and demos.state_names == ("x", "x_dot", "theta", "theta_dot")
    assert len(demos) == 3 and all(e.terminated for e in demos)
    for e in demos:
        assert e.actions is not None and e.rewards is not None
        assert e.actions.shape == (e.length - 1, 1) and set(np.unique(e.actions)) <= {0.0, 1.0}
        np.testing.assert_array_equal(e.rewards, np.ones(e.length - 1))
    assert [e.metadata["reset_seed"] for e in demos] == [0, 1, 2]
    assert json.loads(demos.metadata["custom_data"][0]["state_names"]) == list(demos.state_names)


@pytest.mark.parametrize("bad", ["not a dict", {"a": 1}])
def test_custom_data_must_be_strings(tmp_path: Path, bad: object) -> None:
    from feature4irl_ros.bags.errors import BagError

    with pytest.raises(BagError, match="custom_data"):
        BagWriter(tmp_path / "bag", custom_data=bad if isinstance(bad, dict) else {"k": 3})  # type: ignore[dict-item]


def test_file_without_message_indexes_reads_front_to_back(tmp_path: Path) -> None:
    """The bulk path needs the chunks' message indexes; a file without them reads through mcap's StreamReader."""
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    from mcap.writer import IndexType
    from mcap.writer import Writer as McapWriter

    demos = random_demos(8, n=3)
    bag = write_demonstrations(tmp_path / "bag", demos, env_id="Toy-v0")
    bare = tmp_path / "unindexed.mcap"
    with open(bag / "bag.mcap", "rb") as source, open(bare, "wb") as target:
        out = McapWriter(target, index_types=IndexType.CHUNK)
        out.start(profile="ros2", library="test")
        for record in StreamReader(source).records:
            if isinstance(record, Schema):
                out.register_schema(record.name, record.encoding, record.data)
            elif isinstance(record, Channel):
                out.register_channel(record.topic, record.message_encoding, record.schema_id, record.metadata)
            elif isinstance(record, Message):
                out.add_message(record.channel_id, record.log_time, record.data, record.publish_time)
        out.finish()
    contents = read_mcap(bare)
    assert contents.complete and contents.summary is not None and contents.summary.chunk_indexes
    assert not any(c.message_index_offsets for c in contents.summary.chunk_indexes)
    assert_same_episodes(demos, read_demonstrations(bare))


def test_bags_read_with_rosbags_reader(tmp_path: Path) -> None:
    from rosbags.rosbag2 import Reader

    demos = random_demos(9, n=3)
    path = write_demonstrations(tmp_path / "bag", demos, env_id="Toy-v0", custom_data={"seed": "9"})
    store = typestore()
    with Reader(path) as reader:
        assert reader.message_count == demos.total_states + sum(len(e.actions) for e in demos) + len(demos)
        states = [store.deserialize_cdr(data, conn.msgtype) for conn, _, data in reader.messages()
                  if conn.topic == "/sim/state"]
        custom = reader.storage.metadata.custom
    np.testing.assert_array_equal(np.array([s.observation for s in states]), demos.states)
    assert custom is not None and custom["seed"] == "9" and custom["env_id"] == "Toy-v0"
