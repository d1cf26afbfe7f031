"""Same seeds, same bytes: expert training (separate processes) and bag recording through the ROS graph."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from feature4irl_ros.bags.reader import read_demonstrations
from feature4irl_ros.cli.record import private_ros_env, record_demonstrations
from feature4irl_ros.core.experts import ExpertPolicy, sha256_of
from feature4irl_ros.errors import InputError, MissingFileError
from tests.helpers.processes import train_tiny_cartpole_policy

FEATURE4IRL = str(Path(sys.executable).parent / "feature4irl")


def _train(env_id: str, out: Path, timesteps: int) -> dict[str, str]:
    subprocess.run([FEATURE4IRL, "train-expert", "--env", env_id, "--seed", "0", "--timesteps", str(timesteps),
                    "--eval-episodes", "2", "--no-progress", "--out", str(out)],
                   check=False, capture_output=True, timeout=300)  # exit 1 = below the benchmark: expected here
    stats = json.loads((out / "stats.json").read_text())
    return dict(stats["sha256"])


@pytest.mark.slow
@pytest.mark.parametrize(("env_id", "timesteps"), [("CartPole-v1", 2048), ("Acrobot-v1", 4096)])
def test_train_expert_gives_the_same_files_in_two_processes(tmp_path: Path, env_id: str, timesteps: int) -> None:
    first = _train(env_id, tmp_path / "a" / env_id, timesteps)
    second = _train(env_id, tmp_path / "b" / env_id, timesteps)
    assert first == second
    expected = {"policy.zip", "obs_rms.json"} if env_id == "Acrobot-v1" else {"policy.zip"}
    assert set(first) == expected
    # the saved file is a complete, loadable policy with its normalisation statistics
    policy = ExpertPolicy.load(tmp_path / "a" / env_id / "policy.zip", expected_sha256=first["policy.zip"])
    assert (policy.obs_rms is not None) == (env_id == "Acrobot-v1")


def test_a_different_seed_gives_a_different_policy(tmp_path: Path) -> None:
    from feature4irl_ros.core.experts import train_expert

    for seed in (0, 1):
        train_expert("CartPole-v1", seed=seed, total_timesteps=256).save(tmp_path / str(seed))
    assert sha256_of(tmp_path / "0" / "policy.zip") != sha256_of(tmp_path / "1" / "policy.zip")


def _record_twice(tmp_path: Path, *, episodes: int, reproducible: bool) -> list[Path]:
    """Records the same tiny CartPole policy and seed twice through the ROS graph; the two bag folders."""
    policy = train_tiny_cartpole_policy(tmp_path / "policy.zip")
    bags = []
    for run in ("a", "b"):
        bag = tmp_path / run / "demos"
        record_demonstrations(env_id="CartPole-v1", policy=policy, policy_sha256=sha256_of(policy),
                              episodes=episodes, seed=11, bag=bag, env=private_ros_env(),
                              log_dir=tmp_path / run / "logs", timeout_s=120, reproducible=reproducible)
        bags.append(bag)
    return bags


@pytest.mark.slow
def test_recording_twice_gives_identical_bag_bytes(tmp_path: Path) -> None:
    bags = _record_twice(tmp_path, episodes=6, reproducible=True)
    files = sorted(p.name for p in bags[0].iterdir())
    assert files == ["demos.mcap", "metadata.yaml"]
    for name in files:
        assert (bags[0] / name).read_bytes() == (bags[1] / name).read_bytes(), name
    demos = read_demonstrations(bags[0])
    assert len(demos) == 6
    assert [episode.metadata["reset_seed"] for episode in demos] == list(range(11, 17))
    # simulated log times: one CartPole time step (tau = 0.02 s) per step and per reset, from 0
    with open(bags[0] / "demos.mcap", "rb") as handle:
        times = [message.log_time for _, channel, message in make_reader(handle).iter_messages()
                 if channel.topic == "/sim/state"]
    assert times[0] == 0
    np.testing.assert_array_equal(np.diff(times), 20_000_000)


@pytest.mark.slow
def test_wall_clock_recording_differs_between_runs(tmp_path: Path) -> None:
    """The check above can fail: without simulated stamps two recordings of the same seeds differ."""
    first, second = _record_twice(tmp_path, episodes=2, reproducible=False)
    assert sha256_of(first / "demos.mcap") != sha256_of(second / "demos.mcap")


def test_bad_observation_statistics_are_refused_with_the_fix(tmp_path: Path) -> None:
    from feature4irl_ros.core.experts import train_expert

    train_expert("CartPole-v1", seed=0, total_timesteps=256).save(tmp_path)
    stats = tmp_path / "obs_rms.json"
    for content, match in ((json.dumps({"mean": [0.0] * 3, "var": [1.0] * 3}), "shape"),
                           (json.dumps({"mean": [0.0, float("nan"), 0.0, 0.0], "var": [1.0] * 4}), "finite"),
                           ("{not json", "unreadable")):
        stats.write_text(content)
        with pytest.raises(InputError, match=match):
            ExpertPolicy.load(tmp_path / "policy.zip")
    with pytest.raises(MissingFileError, match=r"obs_rms\.json"):
        ExpertPolicy.load(tmp_path / "policy.zip", obs_rms_path=tmp_path / "missing.json")
