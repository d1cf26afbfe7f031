"""Expert training keeps its work: periodic checkpoints, and the policy so far on Ctrl-C or SIGTERM."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from feature4irl_ros.core.experts import ExpertPolicy, sha256_of, train_expert
from tests.helpers.processes import default_sigint, stop

FEATURE4IRL = str(Path(sys.executable).parent / "feature4irl")


def test_checkpoints_are_loadable_policies_and_do_not_change_the_trained_weights(tmp_path: Path) -> None:
    # Acrobot-v1's expert normalises observations (16 envs × 256 steps = 4096 steps per rollout)
    with_checkpoints = train_expert("Acrobot-v1", seed=0, total_timesteps=8192, progress_every_s=0,
                                    checkpoint_dir=tmp_path / "ckpt", checkpoint_every=4096)
    plain = train_expert("Acrobot-v1", seed=0, total_timesteps=8192, progress_every_s=0)
    with_checkpoints.save(tmp_path / "a")
    plain.save(tmp_path / "b")
    assert sha256_of(tmp_path / "a" / "policy.zip") == sha256_of(tmp_path / "b" / "policy.zip")
    assert sorted(p.name for p in (tmp_path / "ckpt").iterdir()) == ["steps-4096", "steps-8192"]
    for folder in (tmp_path / "ckpt").iterdir():
        assert (folder / "obs_rms.json").is_file()
        policy = ExpertPolicy.load(folder / "policy.zip", algo="ppo")
        assert policy.obs_rms is not None
        assert policy.act(np.zeros((3, 6))).shape == (3,)
    # the first checkpoint holds the statistics of its time, not a reference to the running ones
    first = ExpertPolicy.load(tmp_path / "ckpt" / "steps-4096" / "policy.zip", algo="ppo")
    assert first.obs_rms is not None and with_checkpoints.obs_rms is not None
    assert not np.allclose(first.obs_rms.mean, with_checkpoints.obs_rms.mean)


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["ctrl-c", "sigterm"])
def test_ctrl_c_or_sigterm_saves_the_policy_so_far_and_exits_128_plus_the_signal(tmp_path: Path, signum: int,
                                                                                  code: int) -> None:
    log = tmp_path / "stderr.txt"
    command = [FEATURE4IRL, "train-expert", "--env", "CartPole-v1", "--timesteps", "10000000", "--no-progress",
               "--out", str(tmp_path / "out"), "--checkpoint-dir", str(tmp_path / "ckpt"), "--checkpoint-every", "0"]
    with open(log, "wb") as stderr:
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=stderr, preexec_fn=default_sigint)
    try:
        deadline = time.monotonic() + 120
        while "started:" not in log.read_text() and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.2)
        assert "started:" in log.read_text(), log.read_text()
        time.sleep(2)  # some training
        exited = stop(process, signum, timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    text = log.read_text()
    assert exited == code, text
    saved = list((tmp_path / "ckpt").glob("interrupted-*"))
    assert len(saved) == 1, text
    steps = int(saved[0].name.split("-")[1])
    assert 0 < steps < 10_000_000
    assert f"interrupted at {steps:,} steps; the policy so far is in {saved[0]}" in text
    assert ExpertPolicy.load(saved[0] / "policy.zip", algo="ppo").act(np.zeros((2, 4))).shape == (2,)
    assert not (tmp_path / "out").exists()  # no half-written expert folder
