"""`feature4irl pipeline` end to end at a tiny budget: the main job's own command line, real processes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.helpers.processes import children_of, command_line, is_alive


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
    # the reward the run hands on (CartPole-v1: best_gap), read from its checkpoint, printed by feature name
    from feature4irl_ros.core.checkpoint import RunDirectory

    (only,) = RunDirectory(tmp_path / "run" / "irl").load().state["history"]
    reward = summary["learned_reward"]
    assert reward["rule"] == "best_gap" and reward["weights"] == only["theta_before"]
    assert reward["reward_scale"] == only["reward_scale"]
    assert reward["feature_names"] == [f["name"] for f in summary["features"]] + ["1"]
    assert "learned reward (best_gap): r = " in done.stdout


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


@pytest.mark.slow
def test_sigterm_stops_the_pipeline_and_its_nodes_and_keeps_the_finished_epochs(tmp_path: Path) -> None:
    """``kill <pid>`` of the pipeline (not its group): it stops its nodes as Ctrl-C would, none is orphaned."""
    cli = Path(sys.executable).parent / "feature4irl"
    out, log = tmp_path / "run", tmp_path / "pipeline.log"
    with open(log, "wb") as sink:
        process = subprocess.Popen([str(cli), "pipeline", "--env", "CartPole-v1", "--episodes", "10", "--epochs",
                                    "200", "--timesteps-per-epoch", "512", "--stop-rel-gap", "0", "--max-irl-s", "0",
                                    "--out", str(out)],
                                   stdout=sink, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and process.poll() is None and not list(out.glob("irl/epoch_*")):
            time.sleep(0.5)
        assert list(out.glob("irl/epoch_*")) and process.poll() is None, log.read_text()[-3000:]
        nodes = [pid for pid in children_of(process.pid) if "--ros-args" in command_line(pid)]
        assert any("/irl " in command_line(pid) for pid in nodes), [command_line(pid) for pid in nodes]
        process.send_signal(signal.SIGTERM)
        code = process.wait(timeout=90)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    text = log.read_text()
    assert code == 143, text[-3000:]
    assert not [command_line(pid) for pid in nodes if is_alive(pid)], "nodes outlived the stopped pipeline"
    assert list(out.glob("irl/epoch_*")), text[-3000:]  # finished epochs are kept for a rerun to resume
