"""`feature4irl pipeline` end to end at a tiny budget: the main job's own command line, real processes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest


def _pipeline(out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    cli = Path(sys.executable).parent / "feature4irl"
    return subprocess.run([str(cli), "pipeline", "--episodes", "10", "--epochs", "1", "--timesteps-per-epoch",
                           "512", "--out", str(out), *extra], capture_output=True, text=True, timeout=400)


@pytest.mark.slow
def test_pipeline_runs_every_stage_and_writes_its_summary(tmp_path: Path) -> None:
    done = _pipeline(tmp_path / "run", "--env", "CartPole-v1")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["env_id"] == "CartPole-v1" and summary["expert_episodes"] == 10 and summary["epochs_done"] == 1
    assert "held-out return per epoch" in done.stdout and "learned return:" in done.stdout


@pytest.mark.slow
def test_pipeline_learns_from_the_joint_states_of_a_mujoco_task(tmp_path: Path) -> None:
    done = _pipeline(tmp_path / "run", "--env", "InvertedPendulum-v5", "--state-topic", "/joint_states")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    features = json.loads((tmp_path / "run" / "feature_set.json").read_text())
    assert set(features["state_names"]) == {"slider.position", "hinge.position", "slider.velocity", "hinge.velocity"}
    assert "features chosen: slider." in done.stdout or "features chosen: hinge." in done.stdout


@pytest.mark.slow
def test_an_untabled_mujoco_id_trains_its_own_expert_and_says_so(tmp_path: Path) -> None:
    """InvertedDoublePendulum-v5 has no task-table entry and no shipped expert: generic defaults (SAC)."""
    from feature4irl_ros.core.tasks import known_tasks

    assert "InvertedDoublePendulum-v5" not in known_tasks()
    done = _pipeline(tmp_path / "run", "--env", "InvertedDoublePendulum-v5", "--expert-timesteps", "300",
                     "--episodes", "3", "--timesteps-per-epoch", "256")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "no shipped expert for InvertedDoublePendulum-v5: training one with the true reward (SAC, 300 steps" \
        in done.stdout
    assert "[train-expert InvertedDoublePendulum-v5] started: 0/300 steps" in done.stderr
    assert "[train-expert InvertedDoublePendulum-v5] finished: 300/300 steps" in done.stderr
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["env_id"] == "InvertedDoublePendulum-v5"
