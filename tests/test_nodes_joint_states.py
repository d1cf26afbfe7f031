"""A MuJoCo task through simulator + expert: the bag holds /joint_states beside /sim/state (real processes)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from feature4irl_ros.bags.reader import read_demonstrations
from feature4irl_ros.core.experts import sha256_of


def _record(out: Path, episodes: int) -> None:
    cli = Path(sys.executable).parent / "feature4irl"
    done = subprocess.run([str(cli), "record", "--env", "InvertedPendulum-v5", "--episodes", str(episodes),
                           "--seed", "3", "--out", str(out)], capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]


@pytest.mark.slow
def test_joint_state_bag_is_the_same_demonstration_named_by_joint(tmp_path: Path) -> None:
    first, second = tmp_path / "a" / "bag", tmp_path / "b" / "bag"  # same name: the bag records its file name
    _record(first, 2)
    states = read_demonstrations(first)
    joints = read_demonstrations(first, state_topic="/joint_states", episode_topic="/demo/episode")
    assert joints.state_names == ("slider.position", "hinge.position", "slider.velocity", "hinge.velocity")
    assert [e.length for e in joints] == [e.length for e in states]
    # InvertedPendulum's observation is exactly qpos, qvel: the two topics carry the same numbers
    np.testing.assert_array_equal(joints.states, states.states)
    # the joint states are ordered deterministically although they arrive on their own topic
    _record(second, 2)
    assert sha256_of(first / "bag.mcap") == sha256_of(second / "bag.mcap")
