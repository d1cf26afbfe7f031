"""Bag speed and size: write throughput (``write_demonstrations``, serialising every message, and the
recorder's ``BagWriter.write_cdr`` of received CDR), read throughput of EnvState recordings, MB per
100k steps, and the two fast paths beside the library calls they replace, on the same messages: the
vectorised EnvState decoder (``feature4irl_ros.msgs.codec``) beside rosbags' ``deserialize_cdr`` and the
bulk payload reader (``feature4irl_ros.bags.chunks``) beside rosbags' ``Reader.messages``.

Prints ``name=value`` lines. Demonstrations come from the cached CartPole-v1 expert when it exists
(``.cache/experts/``; ``--source expert`` trains it if missing), otherwise from a seeded random policy.
Usage: ``.venv/bin/python benchmarks/bench_bags.py [--steps 100000] [--source auto|expert|random]``.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from rosbags.rosbag2 import Reader

from feature4irl_ros.bags.reader import read_demonstrations
from feature4irl_ros.bags.source import open_bag
from feature4irl_ros.bags.writer import BagWriter, write_demonstrations
from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.msgs.codec import decode_columns
from feature4irl_ros.msgs.typestore import type_name, typestore

if TYPE_CHECKING:
    from feature4irl_ros.core.evaluation import Policy
    from feature4irl_ros.core.experts import ExpertPolicy

ENV_ID = "CartPole-v1"


def demonstrations(source: str, steps: int, seed: int) -> tuple[Demonstrations, str]:
    import torch

    torch.set_num_threads(1)
    from feature4irl_ros.core.experts import cached_expert, expert_cache_dir, rollout_demonstrations

    have_expert = (expert_cache_dir() / f"{ENV_ID}-seed{seed}" / "policy.zip").is_file()
    policy: ExpertPolicy | Policy
    if source == "expert" or (source == "auto" and have_expert):
        policy = cached_expert(ENV_ID, seed=seed)
        label = "expert"
    else:
        rng = np.random.default_rng(seed)
        policy = lambda obs: rng.integers(0, 2, size=len(obs))  # noqa: E731
        label = "random"
    probe = rollout_demonstrations(policy, ENV_ID, n_episodes=4, seed=seed)
    n_episodes = int(np.ceil(steps / (probe.total_states / len(probe)) * 1.05))
    demos = rollout_demonstrations(policy, ENV_ID, n_episodes=n_episodes, seed=seed)
    while demos.total_states < steps:  # top up with further reset seeds
        demos = demos.combine(rollout_demonstrations(policy, ENV_ID, n_episodes=max(1, n_episodes // 20),
                                                     seed=seed + len(demos)))
    return demos, label


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--source", choices=["auto", "expert", "random"], default="auto")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    demos, label = demonstrations(args.source, args.steps, args.seed)
    n_states = demos.total_states
    n_messages = n_states + sum(len(e.actions) for e in demos if e.actions is not None) + len(demos)
    workdir = Path(tempfile.mkdtemp(prefix="bench_bags_"))
    try:
        write_s = []
        for r in range(args.repeats):
            start = time.perf_counter()
            bag = write_demonstrations(workdir / f"bag{r}", demos, env_id=ENV_ID)
            write_s.append(time.perf_counter() - start)
        size = sum(f.stat().st_size for f in bag.iterdir())
        read_s = []
        for _ in range(args.repeats + 1):
            start = time.perf_counter()
            back = read_demonstrations(bag)
            read_s.append(time.perf_counter() - start)
        assert back.total_states == n_states
        start = time.perf_counter()
        messages = open_bag(bag).read({"/sim/state"})
        bulk_s = time.perf_counter() - start
        start = time.perf_counter()
        with Reader(bag) as reader:
            raw = [data for _, _, data in reader.messages([c for c in reader.connections if c.topic == "/sim/state"])]
        rosbags_reader_s = time.perf_counter() - start
        payloads = messages.payloads
        assert raw == payloads
        every = open_bag(bag).read({"/sim/state", "/sim/action", "/demo/episode"})
        types = {"/sim/state": "EnvState", "/sim/action": "Action", "/demo/episode": "EpisodeSummary"}
        start = time.perf_counter()
        with BagWriter(workdir / "recorded", custom_data={"env_id": ENV_ID}) as writer:
            for topic, msg_type in types.items():
                writer.add_topic(topic, msg_type)
            for topic, log_time, data in zip(every.topic, every.log_time.tolist(), every.payloads, strict=True):
                writer.write_cdr(topic, data, log_time)  # what the expert node does with the CDR it receives
        write_cdr_s = time.perf_counter() - start
        start = time.perf_counter()
        decode_columns(type_name("EnvState"), *messages.joined())
        codec_s = time.perf_counter() - start
        store, sample = typestore(), payloads[:20_000]
        start = time.perf_counter()
        for data in sample:
            store.deserialize_cdr(data, type_name("EnvState"))
        rosbags_s = (time.perf_counter() - start) * len(payloads) / len(sample)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    print(f"source={label}")
    print(f"seed={args.seed}")
    print(f"episodes={len(demos)}")
    print(f"steps={n_states}")
    print(f"messages={n_messages}")
    print(f"write_msgs_per_s={n_messages / min(write_s):.0f}")
    print(f"write_cdr_msgs_per_s={len(every) / write_cdr_s:.0f}")  # recorder path: CDR in, no serialisation
    print(f"read_msgs_per_s={n_states / min(read_s[1:]):.0f}")
    print(f"read_cold_s={read_s[0]:.3f}")
    print(f"payloads_bulk_msgs_per_s={len(payloads) / bulk_s:.0f}")  # bags/chunks.py
    print(f"payloads_rosbags_reader_msgs_per_s={len(payloads) / rosbags_reader_s:.0f}")
    print(f"decode_codec_msgs_per_s={len(payloads) / codec_s:.0f}")  # includes joining the payloads
    print(f"decode_rosbags_msgs_per_s={len(payloads) / rosbags_s:.0f}")
    print(f"bag_mb={size / 1e6:.3f}")
    print(f"mb_per_100k_steps={size / 1e6 * 100_000 / n_states:.3f}")


if __name__ == "__main__":
    main()
